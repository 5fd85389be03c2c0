# An include naming a file that does not exist.
# expect: 3:11 included file 'parts/nowhere.yaml' not found
include: [parts/nowhere.yaml]
trees:
  main_tree: Succeed
