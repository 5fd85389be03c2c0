# A YAML tag naming a Python object.
# expect: 4:13 YAML tag 'tag:yaml.org,2002:python/name:os.system' is not allowed
Wait:
  duration: !!python/name:os.system ''
