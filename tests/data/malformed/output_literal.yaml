# An output port needs a {key} to write to.
# expect: 8:38 output port 'key' needs a {key} reference, not a literal
# path: output_literal/seq/SetBlackboard
Sequence:
  name: seq
  memory: true
  children:
    - SetBlackboard: {value: 1, key: done}
