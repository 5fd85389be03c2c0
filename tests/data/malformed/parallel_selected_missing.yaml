# success_on_selected without the list of children that count.
# expect: 4:1 policy success_on_selected needs 'selected'
# path: parallel_selected_missing/Parallel
Parallel:
  policy: success_on_selected
  children: [Succeed, Running]
