# Franka Panda pick-and-place with evasion (seed 001 as a behaviour tree, design §8).
# The arm grasps the banana on the table, carries it over the tray and drops it in, while two spheres fly
# through the workspace. Sphere positions come only from the two scene cameras (Track); the workcell map
# below is the known static layout of the cell (table, tray, wall, ground), like a CAD model of a real one.
name: pick_and_place
world:
  scene: pick_and_place
  seed: 1
  physics_hz: 240
  tick_hz: 20
  max_sim_time: 40
  options: {camera_size: [160, 120]}
shared:
  # Static obstacle boxes (m, rad; rpy as in URDF): the scene's table, its 0.6-scaled traybox, the wall.
  workcell:
    boxes:
      - {name: ground, center: [0.0, 0.0, -0.05], half_extents: [2.0, 2.0, 0.05]}
      - {name: table, center: [0.55, -0.30, 0.05], half_extents: [0.15, 0.15, 0.05]}
      - {name: tray_floor, center: [0.45, 0.40, 0.003], half_extents: [0.18, 0.18, 0.006]}
      - {name: tray_wall_px, center: [0.60, 0.40, 0.0354], half_extents: [0.006, 0.18, 0.045], rpy: [0.0, 0.5755, 0.0]}
      - {name: tray_wall_nx, center: [0.30, 0.40, 0.0354], half_extents: [0.006, 0.18, 0.045], rpy: [0.0, -0.5755, 0.0]}
      - {name: tray_wall_ny, center: [0.45, 0.25, 0.0354], half_extents: [0.18, 0.006, 0.045], rpy: [0.5755, 0.0, 0.0]}
      - {name: tray_wall_py, center: [0.45, 0.55, 0.0354], half_extents: [0.18, 0.006, 0.045], rpy: [-0.5755, 0.0, 0.0]}
      - {name: wall, center: [0.76, 0.69, 0.30], half_extents: [0.01, 0.13, 0.30], rpy: [0.0, 0.0, -0.6511]}
agents:
  arm:
    robot: {model: panda, base: [0.0, 0.0, 0.0, 0.0]}
    tree: pick_and_place/arm.yaml
    blackboard:
      # End-effector goals (m): over the tray at travel height, and the release point inside its rim.
      over_tray: [0.45, 0.40, 0.30]
      release_point: [0.45, 0.40, 0.14]
