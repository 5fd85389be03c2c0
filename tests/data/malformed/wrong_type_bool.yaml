# 'memory' is a bool; a string is not silently truthy.
# expect: 6:11 expected bool (true/false), got string 'yes please'
# path: wrong_type_bool/seq
Sequence:
  name: seq
  memory: yes please
  children: [Succeed]
