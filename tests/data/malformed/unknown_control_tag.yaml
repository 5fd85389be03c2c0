# A misspelled composite.
# expect: 5:1 unknown node type 'Fallbak'
# path: unknown_control_tag/Fallbak
# hint: did you mean 'Fallback'
Fallbak:
  memory: false
  children: [Fail, Succeed]
