# A SubTree naming a tree id that is not defined.
# expect: 12:25 unknown tree id 'aproach'
# path: subtree_unknown_id/carry/aproach
# hint: did you mean 'approach'
main: carry
trees:
  carry:
    Sequence:
      name: carry
      memory: true
      children:
        - SubTree: {id: aproach}
  approach: {Wait: {duration: "{travel_time}"}}
