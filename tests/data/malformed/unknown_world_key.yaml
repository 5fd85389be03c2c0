# A misspelled world key.
# expect: 4:22 unknown world key 'tick_rate'
# hint: did you mean 'tick_hz'
world: {scene: none, tick_rate: 20}
agents:
  a: {tree: Succeed}
