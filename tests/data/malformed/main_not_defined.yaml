# A library whose main tree is not one of its trees.
# expect: 4:7 main tree 'cary' is not defined
# hint: did you mean 'carry'
main: cary
trees:
  carry: Succeed
