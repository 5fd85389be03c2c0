# One Franka Panda in the empty scene: open the gripper, move to a reaching pose, close the gripper,
# come back. Every move is guarded by a sim-time Timeout.
name: panda_reach
world: {scene: empty, seed: 0, physics_hz: 240, tick_hz: 20, max_sim_time: 20}
agents:
  arm:
    robot: {model: panda, base: [0.0, 0.0, 0.0, 0.0]}
    tree: panda_reach/reach.yaml
    blackboard:
      ready: {panda_joint1: 0.0, panda_joint2: -0.785, panda_joint3: 0.0, panda_joint4: -2.356,
              panda_joint5: 0.0, panda_joint6: 1.571, panda_joint7: 0.785}
      reach: {panda_joint1: 0.6, panda_joint2: 0.3, panda_joint3: 0.0, panda_joint4: -1.8,
              panda_joint5: 0.0, panda_joint6: 2.1, panda_joint7: 0.785}
