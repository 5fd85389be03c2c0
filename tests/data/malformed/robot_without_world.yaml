# A robot needs a physics world.
# expect: 6:14 a robot needs a physics world
# path: a
world: none
agents:
  a: {robot: {model: panda}, tree: Succeed}
