# A misspelled enum value on a leaf port.
# expect: 9:20 'pinsh' is not one of open, close, pinch
# path: bad_enum/seq/Grip
# hint: did you mean 'pinch'
Sequence:
  name: seq
  memory: true
  children:
    - Grip: {mode: pinsh}
