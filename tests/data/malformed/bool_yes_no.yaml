# Booleans follow YAML 1.2: 'on' is the string 'on', so a bool parameter refuses it.
# expect: 6:11 'memory': expected bool (true/false), got string 'on'
# path: bool_yes_no/seq
Sequence:
  name: seq
  memory: on
  children: [Succeed]
