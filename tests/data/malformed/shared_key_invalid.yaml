# Keys of the 'shared' section are relative names (they live under /shared).
# expect: 5:3 invalid blackboard key '/shared/loop'
world: none
shared:
  /shared/loop: []
agents:
  a: {tree: Succeed}
