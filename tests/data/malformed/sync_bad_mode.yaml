# A misspelled Sync mode.
# expect: 12:49 'strat' is not one of start, finish
# path: right/Sync[go]
# hint: did you mean 'start'
world: none
agents:
  left:
    tree:
      Sync: {barrier: go, child: Succeed}
  right:
    tree:
      Sync: {barrier: go, child: Succeed, mode: strat}
