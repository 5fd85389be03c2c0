# A decorator given 'children' instead of 'child'.
# expect: 9:9 a decorator ('Inverter') takes exactly one 'child', not 'children'
# path: decorator_children_key/seq/Inverter
Sequence:
  name: seq
  memory: true
  children:
    - Inverter:
        children: [Succeed]
