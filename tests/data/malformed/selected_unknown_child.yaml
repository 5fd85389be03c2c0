# success_on_selected names a child that does not exist.
# expect: 8:3 selected child 'wiat' is not a child
# path: selected_unknown_child/par
# hint: did you mean 'wait'
Parallel:
  name: par
  policy: success_on_selected
  selected: [wiat]
  children:
    - Wait: {name: wait, duration: 1.0}
    - Running
