# A fixed-length tuple port given three values.
# expect: 8:20 expected 2 values (tuple[float, float]), got 3
# path: wrong_tuple_length/seq/Pace
Sequence:
  name: seq
  memory: true
  children:
    - Pace: {goal: [1.0, 0.0, 0.5]}
