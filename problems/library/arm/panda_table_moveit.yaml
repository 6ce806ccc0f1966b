format_version: 1
name: arm_panda_table_moveit
kind: arm_plan
description: >
  Panda from its home pose to either of two goals beyond a post and a crate on a table.
  Scene and request are MoveIt YAML files (written for this example, not MBM data).
robot: panda
scene:
  moveit: moveit/panda_table_scene.yaml
planners:
  - {id: arm.rrt_connect}
  - {id: arm.ompl.rrt_connect}
time_limit: 5.0
seed: 0
arm_plan:
  moveit_request: moveit/panda_table_request.yaml
expected:
  status: solved
