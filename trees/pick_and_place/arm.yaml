# The arm's tree. Track runs beside the task for the whole episode and keeps {/shared/spheres} fresh from
# the cameras. Every motion is guarded: when DangerNear fires, the motion is halted and Evade moves the arm
# away (avoidance cost first, goal second) until the danger has passed, then the motion resumes. The carry
# to the tray also plans again after an evasion, from wherever the arm ended up; it keeps a wider margin
# (7 cm) because arm and spheres both move fast there. An evasion while reaching into the tray heads for
# the travel height above it, not for the release point between the tray walls.
# Once Grasp has closed the fingers it writes {held_object}, balls covering the banana in the hand frame from
# its camera points; DangerNear, Evade and Plan check (and Evade repels) them while the gripper is closed.
main: pick_and_place
trees:
  carry_to_tray:
    Fallback:
      name: carry_to_tray
      memory: false
      children:
        - Sequence:
            name: guarded_navigate
            memory: false
            children:
              - Inverter: {child: {DangerNear: {spheres: "{/shared/spheres}", held_object: "{held_object}", margin: 0.07}}}
              - Navigate: {path: "{path}", speed: 1.2}
        - SuccessIsRunning:
            child:
              Sequence:
                name: evade_and_replan
                memory: true
                children:
                  - Evade: {spheres: "{/shared/spheres}", held_object: "{held_object}", goal_position: "{over_tray}"}
                  - Plan:
                      name: replan
                      goal_position: "{over_tray}"
                      spheres: "{/shared/spheres}"
                      planner: rrt_connect
                      held_object: "{held_object}"
                      path: "{path}"
  pick_and_place:
    Parallel:
      name: pick_and_place
      policy: success_on_selected
      selected: [task]
      children:
        - Track:
            colours: {sphere_red: [170, 8], sphere_blue: [105, 125]}
            cameras: [scene, side]
            capture_period: 0.05
            spheres: "{/shared/spheres}"
        - Sequence:
            name: task
            memory: true
            children:
              - Fallback:
                  name: guarded_grasp
                  memory: false
                  children:
                    - Sequence:
                        memory: false
                        children:
                          - Inverter: {child: {DangerNear: {spheres: "{/shared/spheres}", held_object: "{held_object}"}}}
                          - Grasp: {colour: [20, 35, 120, 80], cameras: [scene, side], perceive_s: 0.5, held_object: "{held_object}"}
                    - SuccessIsRunning: {child: {Evade: {spheres: "{/shared/spheres}", held_object: "{held_object}"}}}
              - Fallback:
                  name: guarded_retract
                  memory: false
                  children:
                    - Sequence:
                        memory: false
                        children:
                          - Inverter: {child: {DangerNear: {spheres: "{/shared/spheres}", held_object: "{held_object}"}}}
                          - Retract: {height: 0.30}
                    - SuccessIsRunning: {child: {Evade: {spheres: "{/shared/spheres}", held_object: "{held_object}"}}}
              - Plan:
                  name: plan
                  goal_position: "{over_tray}"
                  spheres: "{/shared/spheres}"
                  planner: rrt_connect
                  held_object: "{held_object}"
                  path: "{path}"
              - Timeout:
                  duration: 20.0
                  child: {SubTree: {id: carry_to_tray, remap: {path: "{path}", over_tray: "{over_tray}", held_object: "{held_object}"}}}
              - Fallback:
                  name: guarded_reach
                  memory: false
                  children:
                    - Sequence:
                        memory: false
                        children:
                          - Inverter: {child: {DangerNear: {spheres: "{/shared/spheres}", held_object: "{held_object}"}}}
                          - Reach: {goal_position: "{release_point}", spheres: "{/shared/spheres}", speed: 0.2}
                    - SuccessIsRunning: {child: {Evade: {spheres: "{/shared/spheres}", held_object: "{held_object}", goal_position: "{over_tray}"}}}
              - Fallback:
                  name: guarded_release
                  memory: false
                  children:
                    - Sequence:
                        memory: false
                        children:
                          - Inverter: {child: {DangerNear: {spheres: "{/shared/spheres}", held_object: "{held_object}"}}}
                          - Release: {lift: 0.10, settle_s: 1.0}
                    - SuccessIsRunning: {child: {Evade: {spheres: "{/shared/spheres}", held_object: "{held_object}"}}}
