# A misspelled enum value on a control parameter (Parallel policy).
# expect: 7:11 'success_on_al' is not one of success_on_all, success_on_one, success_on_selected
# path: bad_control_enum/par
# hint: did you mean 'success_on_all'
Parallel:
  name: par
  policy: success_on_al
  children: [Succeed, Succeed]
