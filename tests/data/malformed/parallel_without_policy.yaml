# A py_trees Parallel (it gives synchronise) must state its policy; without policy parameters it is BT.CPP's.
# expect: 4:1 'Parallel' needs 'policy'
# path: parallel_without_policy/Parallel
Parallel:
  synchronise: true
  children: [Succeed, Succeed]
