# A list[float] port with a non-number element.
# expect: 8:43 element 1: expected float, got string 'far'
# path: wrong_list_element/seq/Pace
Sequence:
  name: seq
  memory: true
  children:
    - Pace: {goal: [1.0, 0.0], waypoints: [0.5, far]}
