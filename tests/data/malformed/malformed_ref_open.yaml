# A reference without its closing brace.
# expect: 8:22 malformed reference '{a'
# path: malformed_ref_open/seq/Log
Sequence:
  name: seq
  memory: true
  children:
    - Log: {message: "{a"}
