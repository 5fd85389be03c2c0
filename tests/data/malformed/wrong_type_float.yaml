# A string where a float port is declared.
# expect: 9:22 port 'height' (float): expected float, got string 'high'
# path: wrong_type_float/seq/Heft
Sequence:
  name: seq
  memory: true
  children:
    - Succeed
    - Heft: {height: high}
