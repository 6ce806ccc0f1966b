format_version: 1
name: arm_planar2r_enclosed_goal
kind: arm_plan
description: >
  No path exists: a box next to the base stops link 1 for a band of joint-1 angles around
  45 degrees, and joint 1 cannot wrap past its limits (+-pi), so the goal's region of the joint
  space is closed off from the start's. Start and goal are both collision-free; the planner
  must fail at the time limit, never return a path.
robot: planar2r
scene:
  obstacles:
    - {name: pillar, type: box, size: [0.3, 0.3, 0.3], pose: {position: [0.6, 0.6, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: arm.rrt_connect}
time_limit: 0.5
seed: 0
arm_plan:
  start: [0.0, 0.5]
  goal: [1.6, -0.5]
expected:
  status: failed
