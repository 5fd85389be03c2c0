# A reference whose key is not a blackboard name.
# expect: 4:18 invalid blackboard key 'travel time'
# path: invalid_key/Wait
Wait: {duration: "{travel time}"}
