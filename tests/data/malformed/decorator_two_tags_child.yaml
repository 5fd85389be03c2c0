# A decorator whose 'child' mapping names two nodes.
# expect: 6:10 a decorator ('Timeout') takes exactly one child, got 2 (Succeed, Fail)
# path: decorator_two_tags_child/Timeout
Timeout:
  duration: 1.0
  child: {Succeed: {}, Fail: {}}
