# hostile (limits): a negative time limit
format_version: 1
name: hostile_traj
kind: trajectory
description: two joints through three waypoints
planners:
  - {id: traj.cubic}
time_limit: -1
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [0.5, 1.0], [1.0, 0.0]]
  limits: {velocity: 1.0, acceleration: 2.0}
