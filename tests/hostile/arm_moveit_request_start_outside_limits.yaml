# hostile (semantics): a MoveIt request whose start has panda_joint4 beyond its limit
format_version: 1
name: hostile_panda_request
kind: arm_plan
description: the Panda from a request whose start is outside the limits
robot: panda
planners:
  - {id: arm.rrt_connect}
time_limit: 2.0
seed: 0
arm_plan:
  moveit_request: moveit/request_start_outside_limits.yaml
