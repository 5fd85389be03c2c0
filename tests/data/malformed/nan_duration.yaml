# A NaN is never a meaningful duration; it would also slip past the '>= 0' check.
# expect: 5:13 'duration': expected float, got .nan (not a number)
# path: nan_duration/Timeout
Timeout:
  duration: .nan
  child: Running
