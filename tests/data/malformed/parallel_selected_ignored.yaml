# 'selected' with another policy would be silently ignored: it is an error instead.
# expect: 6:3 'selected' only applies to policy success_on_selected
# path: parallel_selected_ignored/Parallel
Parallel:
  policy: success_on_all
  selected: [Succeed]
  children: [Succeed, Running]
