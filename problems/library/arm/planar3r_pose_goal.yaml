format_version: 1
name: arm_planar3r_pose_goal
kind: arm_plan
description: >
  Planar 3R arm to an end-effector pose (position and heading in the plane); the goal becomes
  a set of IK solutions, any of which the planner may reach.
robot: planar3r
scene:
  obstacles:
    - {name: post, type: cylinder, radius: 0.15, length: 0.3, pose: {position: [1.3, 1.0, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: arm.rrt_connect}
time_limit: 2.0
seed: 0
arm_plan:
  start: [0.0, 0.3, 0.3]
  goal_pose: {position: [0.2, 1.9, 0.0], rpy: [0.0, 0.0, 2.0], position_tolerance: 0.001, orientation_tolerance: 0.01}
expected:
  status: solved
