format_version: 1
name: arm_planar2r_around_disc
kind: arm_plan
description: >
  Planar 2R arm (1 m links) swinging its forearm around a disc that blocks the straight
  joint-space motion.
robot: planar2r
scene:
  obstacles:
    - {name: disc, type: cylinder, radius: 0.25, length: 0.3, pose: {position: [1.5, 0.6, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: arm.rrt_connect}
  - {id: arm.ompl.rrt_connect}
  - {id: arm.ompl.rrt_star, options: {search: {improve_time_s: 0.2}}}
time_limit: 2.0
seed: 0
arm_plan:
  start: [-0.3, 0.3]
  goal: [0.9, -0.6]
expected:
  status: solved
