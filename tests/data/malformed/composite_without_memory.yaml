# memory is never implicit: py_trees and BT.CPP disagree on the default.
# expect: 8:7 'Sequence' needs 'memory'
# path: composite_without_memory/outer/Sequence
Sequence:
  name: outer
  memory: true
  children:
    - Sequence:
        children: [Succeed]
