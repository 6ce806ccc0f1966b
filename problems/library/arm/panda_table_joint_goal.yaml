format_version: 1
name: arm_panda_table_joint_goal
kind: arm_plan
description: >
  Panda from home to a goal behind the post on the table (the straight joint-space line hits
  the post), scene from a MoveIt PlanningScene file.
robot: panda
scene:
  moveit: moveit/panda_table_scene.yaml
planners:
  - {id: arm.rrt_connect, options: {search: {range: 1.0}}}
  - {id: arm.ompl.bit_star, options: {search: {improve_time_s: 0.2}}}
time_limit: 5.0
seed: 1
arm_plan:
  start: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  goal: [-0.314, 0.62, 1.095, -1.571, -0.906, 1.479, 0.697]
expected:
  status: solved
