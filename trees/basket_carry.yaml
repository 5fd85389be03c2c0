# The main demo (seed 000 §V): two NAO-like humanoids scan a basket from their observing poses, walk to
# it, hook its handle with one forearm each (topological search, secure entanglement across agents),
# stand up together, carry it 1.3 m in formation and set it down.
#   bt run trees/basket_carry.yaml --record basket.mp4
name: basket_carry
world:
  scene: basket_carry
  seed: 0
  physics_hz: 240
  tick_hz: 20
  max_sim_time: 90
agents:
  left:
    robot: {model: nao, base: [-0.70, -0.064, 0.0, 0.0], posture: crouch}
    tree: basket_carry/hooker.yaml
    blackboard:
      ready_arms: {LShoulderPitch: 0.4, LShoulderRoll: 1.25, LElbowYaw: 0.0, LElbowRoll: -0.05, LWristYaw: 0.0,
                   RShoulderPitch: 0.4, RShoulderRoll: -1.25, RElbowYaw: 0.0, RElbowRoll: 0.05, RWristYaw: 0.0}
      carry_goal: [1.2, 0.0]
  right:
    robot: {model: nao, base: [0.70, 0.064, 0.0, 180.0], posture: crouch}
    tree: basket_carry/hooker.yaml
    blackboard:
      ready_arms: {LShoulderPitch: 0.4, LShoulderRoll: 1.25, LElbowYaw: 0.0, LElbowRoll: -0.05, LWristYaw: 0.0,
                   RShoulderPitch: 0.4, RShoulderRoll: -1.25, RElbowYaw: 0.0, RElbowRoll: 0.05, RWristYaw: 0.0}
      carry_goal: [1.2, 0.0]
