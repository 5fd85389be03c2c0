# A misspelled scene name (needs the simulation layer's scene catalog).
# requires: bt.sim
# expect: 6:16 unknown scene 'basket_cary'
# path: world
# hint: did you mean 'basket_carry'
world: {scene: basket_cary, seed: 0}
agents:
  a: {tree: Succeed}
