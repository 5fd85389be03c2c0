# include_cycle.yaml includes parts/cycle_b.yaml, which includes include_cycle.yaml again.
# expect: parts/cycle_b.yaml:2:11 include cycle: include_cycle.yaml -> parts/cycle_b.yaml -> include_cycle.yaml
include: [parts/cycle_b.yaml]
trees:
  top: {SubTree: {id: helper}}
