# A misspelled agent key.
# expect: 7:22 unknown agent key 'blackbord'
# path: a
# hint: did you mean 'blackboard'
world: none
agents:
  a: {tree: Succeed, blackbord: {x: 1}}
