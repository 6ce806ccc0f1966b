format_version: 1
name: arm_planar3r_goal_set
kind: arm_plan
description: >
  Planar 3R arm among two boxes with a goal set of three configurations; any one of them
  solves the problem.
robot: planar3r
scene:
  obstacles:
    - {name: left_box, type: box, size: [0.4, 0.4, 0.3], pose: {position: [1.2, 1.3, 0.0], rpy: [0, 0, 0.3]}}
    - {name: right_box, type: box, size: [0.5, 0.3, 0.3], pose: {position: [1.6, -0.9, 0.0], rpy: [0, 0, -0.2]}}
planners:
  - {id: arm.rrt_connect}
  - {id: arm.ompl.kpiece1}
time_limit: 2.0
seed: 0
arm_plan:
  start: [1.2, -0.4, -0.4]
  goals:
    - [-0.9, 0.8, 0.6]
    - [-1.2, 1.0, 1.0]
    - [-0.6, -0.3, -0.2]
expected:
  status: solved
