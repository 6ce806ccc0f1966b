# hostile (semantics): a waypoint beyond the robot limits
format_version: 1
name: hostile_traj
kind: trajectory
description: two joints through three waypoints
robot: planar2r
planners:
  - {id: traj.cubic}
time_limit: 5
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [0.5, 4.0], [1.0, 0.0]]
  limits: {velocity: 1.0, acceleration: 2.0}
