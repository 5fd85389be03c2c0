# Only one agent syncs on 'lift': the barrier would release at once.
# expect: 12:13 barrier 'lift' has a single party (left)
# path: left/carry/Sync[lift]
world: none
agents:
  left:
    tree:
      Sequence:
        name: carry
        memory: true
        children:
          - Sync: {barrier: lift, child: Succeed}
  right:
    tree: Succeed
