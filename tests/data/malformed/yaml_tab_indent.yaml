# A tab used for indentation.
# expect: 5:1 YAML syntax error
Sequence:
  name: seq
	memory: true
  children: [Succeed]
