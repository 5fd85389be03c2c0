# A Parallel must state its policy.
# expect: 4:1 'Parallel' needs 'policy'
# path: parallel_without_policy/Parallel
Parallel:
  children: [Succeed, Succeed]
