# A leaf's ports written as a bare value instead of a mapping.
# expect: 8:13 the parameters of 'Wait' must be a mapping
# path: node_params_not_mapping/seq/Wait
Sequence:
  name: seq
  memory: true
  children:
    - Wait: 1.0
