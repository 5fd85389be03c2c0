# A key indented deeper than its siblings: not valid block YAML.
# expect: 5:11 YAML syntax error
Sequence:
  name: seq
    memory: true
  children: [Succeed]
