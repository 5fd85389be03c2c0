# The physics rate must be a whole multiple of the tick rate.
# requires: bt.sim
# expect: 5:40 physics_hz (240) must be a whole multiple of tick_hz (70)
# path: world
world: {scene: empty, physics_hz: 240, tick_hz: 70}
agents:
  a: {tree: Succeed}
