# A decorator with a list of two children.
# expect: 11:11 a decorator ('Inverter') takes exactly one child, got 2
# path: decorator_two_children/seq/Inverter
# hint: wrap several children in a Sequence
Sequence:
  name: seq
  memory: true
  children:
    - Inverter:
        child:
          - Succeed
          - Fail
