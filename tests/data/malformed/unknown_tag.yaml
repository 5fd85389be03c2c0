# A misspelled leaf tag.
# expect: 9:7 unknown node type 'Wiat'
# path: unknown_tag/seq/Wiat
# hint: did you mean 'Wait'
Sequence:
  name: seq
  memory: true
  children:
    - Wiat: {duration: 1.0}
