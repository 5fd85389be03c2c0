# Three agents, three barriers of two parties each, met in a cycle: p waits at a for r, r at c for q,
# q at b for p. No two agents meet two barriers in opposite orders, yet all three wait for ever.
# expect: 18:13 possible deadlock: barriers a -> b -> c -> a form a cycle: p meets 'a' before 'b', q meets 'b' before 'c', r meets 'c' before 'a'
# path: p/s/Sync[a]
# note: 19:13 p then meets 'b' here (p/s/Sync[b])
# note: 26:13 q meets 'b' here (q/s/Sync[b])
# note: 27:13 q then meets 'c' here (q/s/Sync[c])
# note: 34:13 r meets 'c' here (r/s/Sync[c])
# note: 35:13 r then meets 'a' here (r/s/Sync[a])
world: none
agents:
  p:
    tree:
      Sequence:
        name: s
        memory: true
        children:
          - Sync: {barrier: a, child: Succeed}
          - Sync: {barrier: b, child: Succeed}
  q:
    tree:
      Sequence:
        name: s
        memory: true
        children:
          - Sync: {barrier: b, child: Succeed}
          - Sync: {barrier: c, child: Succeed}
  r:
    tree:
      Sequence:
        name: s
        memory: true
        children:
          - Sync: {barrier: c, child: Succeed}
          - Sync: {barrier: a, child: Succeed}
