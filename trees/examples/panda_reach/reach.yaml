main: reach_and_return
trees:
  move:
    Timeout:
      duration: 5.0
      child:
        MoveJoints: {positions: "{target}", tolerance: 0.01, max_velocity: 1.5}
  reach_and_return:
    Sequence:
      name: demo
      memory: true
      children:
        - SetGripper: {width: 0.08}
        - SubTree: {id: move, name: to_reach, remap: {target: "{reach}"}}
        - SetGripper: {width: 0.0}
        - SubTree: {id: move, name: to_ready, remap: {target: "{ready}"}}
        - Log: {message: "reached and returned"}
