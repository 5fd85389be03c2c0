# A misspelled input port.
# expect: 9:14 unknown port 'heigth' for 'Heft'
# path: misspelled_port/seq/Heft
# hint: did you mean 'height'
Sequence:
  name: seq
  memory: true
  children:
    - Heft: {heigth: 0.15}
