# Dates are not values tree files use.
# expect: 5:40 reads as a date
world: none
agents:
  a: {tree: Succeed, blackboard: {day: 2026-12-12}}
