# An alias that refers to the list it is in would never end.
# expect: 5:38 recursive structure
world: none
agents:
  a: {tree: Succeed, blackboard: {x: &r [1, *r]}}
