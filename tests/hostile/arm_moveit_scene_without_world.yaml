# hostile (semantics): a MoveIt scene file without world
format_version: 1
name: hostile_arm
kind: arm_plan
description: planar 2R swinging around a disc
robot: planar2r
scene:
  moveit: moveit/scene_without_world.yaml
planners:
  - {id: arm.rrt_connect}
time_limit: 2.0
seed: 0
arm_plan:
  start: [-0.3, 0.3]
  goal: [0.9, -0.6]
