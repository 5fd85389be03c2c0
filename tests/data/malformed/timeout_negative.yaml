# A negative duration in sim seconds.
# expect: 5:13 'duration' must be >= 0
# path: timeout_negative/Timeout
Timeout:
  duration: -2.0
  child: Running
