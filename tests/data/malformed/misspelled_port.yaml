# A misspelled input port.
# expect: 9:14 unknown port 'heigth' for 'Lift'
# path: misspelled_port/seq/Lift
# hint: did you mean 'height'
Sequence:
  name: seq
  memory: true
  children:
    - Lift: {heigth: 0.15}
