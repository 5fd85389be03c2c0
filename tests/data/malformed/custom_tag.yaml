# A custom application tag.
# expect: 5:13 YAML tag '!Ref' is not allowed
# hint: remove the tag
Wait:
  duration: !Ref travel_time
