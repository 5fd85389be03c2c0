# Tree 'a' inserts 'b', which inserts 'a' again.
# expect: 12:21 recursive SubTree: a -> b -> a
# path: recursive_subtree/a/b/a
main: a
trees:
  a:
    Sequence:
      name: a
      memory: true
      children:
        - SubTree: {id: b}
  b: {SubTree: {id: a}}
