# A key remapped to a literal cannot be the target of an output port.
# expect: 12:36 'done' is remapped to a literal by the SubTree and cannot be written
# path: subtree_literal_written/main/mark/SetBlackboard
main: main
trees:
  main:
    Sequence:
      name: main
      memory: true
      children: [{SubTree: {id: mark, remap: {done: true}}}]
  mark:
    SetBlackboard: {value: 1, key: "{done}"}
