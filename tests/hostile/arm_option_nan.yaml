# hostile (nan_inf): a NaN improvement time
format_version: 1
name: hostile_arm
kind: arm_plan
description: planar 2R swinging around a disc
robot: planar2r
scene:
  obstacles:
    - {name: disc, type: cylinder, radius: 0.25, length: 0.3, pose: {position: [1.5, 0.6, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: arm.ompl.rrt_star, options: {search: {improve_time_s: .nan}}}
time_limit: 2.0
seed: 0
arm_plan:
  start: [-0.3, 0.3]
  goal: [0.9, -0.6]
