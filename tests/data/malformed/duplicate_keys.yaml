# The same key twice in one mapping: never a silent last-wins.
# expect: 8:3 duplicate key 'memory'
# hint: first given at line 6
Sequence:
  name: seq
  memory: true
  children: [Succeed]
  memory: false
