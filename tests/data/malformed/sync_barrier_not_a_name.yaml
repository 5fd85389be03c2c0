# A barrier name must be a string; the node path stays readable.
# expect: 8:23 'barrier': expected str, got a list of 2
# path: a/Sync
world: none
agents:
  a:
    tree:
      Sync: {barrier: [go, now], child: Succeed}
  b: {tree: Succeed}
