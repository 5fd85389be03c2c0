# A misspelled parameter of a composite (and so its required 'memory' is missing too).
# expect: 7:3 unknown parameter 'memroy' for 'Sequence'
# path: misspelled_control_param/seq
# hint: did you mean 'memory'
Sequence:
  name: seq
  memroy: true
  children: [Succeed]
