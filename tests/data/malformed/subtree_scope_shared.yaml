# Two instances of one tree in different branches would get the same scope and share private keys.
# expect: 13:48 this SubTree's scope /subtree_scope_shared/pause is already the scope of subtree_scope_shared/Sequence/Sequence/pause
# path: subtree_scope_shared/Sequence/Sequence#2/pause
# hint: give one of them a distinct 'name'
# note: 12:48 subtree_scope_shared/Sequence/Sequence/pause uses /subtree_scope_shared/pause
main: main
trees:
  main:
    Sequence:
      memory: true
      children:
        - Sequence: {memory: true, children: [{SubTree: {id: pause}}]}
        - Sequence: {memory: true, children: [{SubTree: {id: pause}}]}
  pause: {SetBlackboard: {value: 1, key: "{private}"}}
