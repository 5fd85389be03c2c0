# Infinite rates would never advance the clock.
# expect: 3:31 expected a finite float
world: {scene: none, tick_hz: .inf}
agents:
  a: {tree: Succeed}
