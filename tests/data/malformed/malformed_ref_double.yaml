# Two references concatenated: a port binds one key or one literal.
# expect: 8:22 malformed reference '{a}{b}'
# path: malformed_ref_double/seq/Log
Sequence:
  name: seq
  memory: true
  children:
    - Log: {message: "{a}{b}"}
