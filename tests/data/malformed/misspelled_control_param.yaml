# A misspelled parameter of a composite (read as a BT.CPP Sequence, which takes no parameters).
# expect: 7:3 unknown parameter 'memroy' for 'Sequence'
# path: misspelled_control_param/seq
# hint: did you mean 'memory'
Sequence:
  name: seq
  memroy: true
  children: [Succeed]
