# hostile (numbers): a boolean velocity limit
format_version: 1
name: hostile_traj
kind: trajectory
description: two joints through three waypoints
planners:
  - {id: traj.cubic}
time_limit: 5
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [0.5, 1.0], [1.0, 0.0]]
  limits: {velocity: true, acceleration: 2.0}
