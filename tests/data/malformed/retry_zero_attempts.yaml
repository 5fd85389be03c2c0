# A Retry with no attempt at all would never run its child.
# expect: 5:13 'attempts' must be >= 1
# path: retry_zero_attempts/Retry
Retry:
  attempts: 0
  child: Succeed
