# left meets 'a' then 'b'; right meets 'b' then 'a': each may wait for the other for ever.
# expect: 15:13 possible deadlock: left meets barrier 'a' before 'b', right meets them in the opposite order
# path: left/s/Sync[a]
# note: 16:13 left then meets 'b' here (left/s/Sync[b])
# note: 23:13 right meets 'b' first here (right/s/Sync[b])
# note: 24:13 right then meets 'a' here (right/s/Sync[a])
world: none
agents:
  left:
    tree:
      Sequence:
        name: s
        memory: true
        children:
          - Sync: {barrier: a, child: Succeed}
          - Sync: {barrier: b, child: Succeed}
  right:
    tree:
      Sequence:
        name: s
        memory: true
        children:
          - Sync: {barrier: b, child: Succeed}
          - Sync: {barrier: a, child: Succeed}
