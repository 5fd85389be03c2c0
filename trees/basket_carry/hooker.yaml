# One hooking agent of the basket carry (both agents run this tree). Shared state: {/shared/team} (bases
# and arm chains of the team), {/shared/loop}, {/shared/basket_cloud}, {/shared/loop_edges} (F: E -> A).
Sequence:
  name: carry
  memory: true
  children:
    - MoveJoints: {name: ready_arms, positions: "{ready_arms}", tolerance: 0.03, max_velocity: 1.5}
    - Scan:
        team: "{/shared/team}"
        team_out: "{/shared/team}"
        shared_loop: "{/shared/loop}"
        loop: "{/shared/loop}"
        object_cloud: "{/shared/basket_cloud}"
        edge_owner: "{/shared/loop_edges}"
        grasp_pose: "{grasp_pose}"
    - Walk: {goal: "{grasp_pose}", speed: 0.1, team: "{/shared/team}", team_out: "{/shared/team}"}
    - Retry:
        attempts: 3
        child:
          Sync:
            barrier: at_basket
            child:
              Entangle:
                loop: "{/shared/loop}"
                object_cloud: "{/shared/basket_cloud}"
                edge_owner: "{/shared/loop_edges}"
                team: "{/shared/team}"
                team_out: "{/shared/team}"
                search_nodes: "{search_nodes}"
                search_seconds: "{search_seconds}"
    - SecureCheck: {loop: "{/shared/loop}", team: "{/shared/team}", team_out: "{/shared/team}", secure: "{/shared/secure}"}
    - Sync:
        barrier: lift
        child:
          Lift: {posture: stand, duration: 1.5, team: "{/shared/team}", team_out: "{/shared/team}"}
    - Sync:
        barrier: carry
        child:
          Transport: {goal: "{carry_goal}", speed: 0.1, team: "{/shared/team}", team_out: "{/shared/team}"}
    - Sync:
        barrier: set_down
        child:
          ReleaseHook: {team: "{/shared/team}", team_out: "{/shared/team}"}
