# 'parties' is 'auto' or a list; a single name is a mistake.
# expect: 8:27 'parties' is 'auto' or a list of agent names
# path: a/Sync[go]
world: none
agents:
  a:
    tree:
      Sync: {barrier: go, parties: b, child: Succeed}
  b:
    tree:
      Sync: {barrier: go, child: Succeed}
