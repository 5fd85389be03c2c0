# A fractional number where an int parameter is declared.
# expect: 5:16 'num_success': expected int, got float 2.5
# path: wrong_type_int/Repeat
Repeat:
  num_success: 2.5
  child: Succeed
