# A misspelled top-level scenario key.
# expect: 5:1 unknown scenario key 'descripton'
# hint: did you mean 'description'
name: typo
descripton: the description key is misspelled
world: none
agents:
  a: {tree: Succeed}
