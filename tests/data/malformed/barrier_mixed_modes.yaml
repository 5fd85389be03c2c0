# One barrier name used in start mode by one agent and in finish mode by the other.
# expect: 12:7 barrier 'go' is used with both start and finish modes
# path: right/Sync[go]
# note: 9:7 left/Sync[go] uses mode start
world: none
agents:
  left:
    tree:
      Sync: {barrier: go, mode: start, child: Succeed}
  right:
    tree:
      Sync:
        barrier: go
        mode: finish
        child: Succeed
