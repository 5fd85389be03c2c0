# A misspelled enum value on a leaf port.
# expect: 9:20 'pinsh' is not one of open, close, pinch
# path: bad_enum/seq/Grab
# hint: did you mean 'pinch'
Sequence:
  name: seq
  memory: true
  children:
    - Grab: {mode: pinsh}
