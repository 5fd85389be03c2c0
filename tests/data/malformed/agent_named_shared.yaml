# 'shared' is the namespace agents exchange data in; no agent may take it.
# expect: 6:3 invalid agent name 'shared'
world: none
agents:
  left: {tree: Succeed}
  shared: {tree: Succeed}
