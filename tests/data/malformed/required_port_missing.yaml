# Wait needs its duration.
# expect: 8:7 'Wait' needs input port 'duration' (float)
# path: required_port_missing/seq/Wait
Sequence:
  name: seq
  memory: true
  children:
    - Wait: {}
