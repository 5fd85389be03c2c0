# Explicit parties naming an agent that does not exist.
# expect: 9:7 barrier 'go': unknown party 'rihgt'
# path: left/Sync[go]
# hint: did you mean 'right'
world: none
agents:
  left:
    tree:
      Sync: {barrier: go, parties: [left, rihgt], child: Succeed}
  right:
    tree:
      Sync: {barrier: go, parties: [left, rihgt], child: Succeed}
