# A composite given 'child' instead of 'children'.
# expect: 7:3 a composite ('Selector') takes 'children' (a list), not 'child'
# path: composite_child_key/sel
Selector:
  name: sel
  memory: false
  child: Succeed
