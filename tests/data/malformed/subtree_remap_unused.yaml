# A SubTree remaps a key the inserted tree never uses.
# expect: 12:43 tree 'approach' uses no key 'travel_tme'
# path: subtree_remap_unused/carry/approach
# hint: did you mean 'travel_time'
main: carry
trees:
  carry:
    Sequence:
      name: carry
      memory: true
      children:
        - SubTree: {id: approach, remap: {travel_tme: 2.0}}
  approach: {Wait: {duration: "{travel_time}"}}
