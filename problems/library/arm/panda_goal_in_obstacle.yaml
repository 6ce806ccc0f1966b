format_version: 1
name: arm_panda_goal_in_obstacle
kind: arm_plan
description: >
  The goal configuration puts the Panda's hand inside a box: the planner must answer
  infeasible at once and name the contact (no search is run).
robot: panda
scene:
  moveit: moveit/panda_table_scene.yaml
  obstacles:
    - {name: block, type: box, size: [0.2, 0.2, 0.2], pose: {position: [0.576, 0.231, 0.317], rpy: [0, 0, 0]}}
planners:
  - {id: arm.rrt_connect}
time_limit: 5.0
seed: 0
arm_plan:
  start: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  goal: [-0.314, 0.62, 1.095, -1.571, -0.906, 1.479, 0.697]
expected:
  status: infeasible
