# memory is never implicit for py_trees' Selector (a Sequence or Fallback without memory is BT.CPP's).
# expect: 8:7 'Selector' needs 'memory'
# path: composite_without_memory/outer/Selector
Sequence:
  name: outer
  memory: true
  children:
    - Selector:
        children: [Succeed]
