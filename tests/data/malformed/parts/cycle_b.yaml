# Half of the include cycle of ../include_cycle.yaml.
include: [../include_cycle.yaml]
trees:
  helper: Succeed
