# A YAML tag that would run a shell command under an unsafe loader.
# expect: 7:22 YAML tag 'tag:yaml.org,2002:python/object/apply:os.system' is not allowed
Sequence:
  name: seq
  memory: true
  children:
    - Log: {message: !!python/object/apply:os.system ["echo pwned"]}
