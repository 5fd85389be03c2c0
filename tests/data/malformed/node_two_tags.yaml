# A child mapping with two tags (the parameters of Wait were not indented under it).
# expect: 8:7 a node is a mapping with exactly one tag; found 2 keys (Wait, duration)
# hint: indent the node's parameters under its tag
Sequence:
  name: seq
  memory: true
  children:
    - Wait:
      duration: 1.0
