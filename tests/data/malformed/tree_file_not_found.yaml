# An agent's tree file that does not exist.
# expect: 6:13 tree file 'parts/no_such_tree.yaml' not found
# path: a
world: none
agents:
  a: {tree: parts/no_such_tree.yaml}
