# An unclosed flow sequence.
# expect: 7:1 YAML syntax error
Sequence:
  name: seq
  memory: true
  children: [Succeed, Fail
