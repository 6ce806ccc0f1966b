# hostile (numbers): grid points as text
format_version: 1
name: hostile_traj
kind: trajectory
description: two joints through three waypoints
planners:
  - {id: traj.toppra, options: {gridpoints: "100"}}
time_limit: 5
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [0.5, 1.0], [1.0, 0.0]]
  limits: {velocity: 1.0, acceleration: 2.0}
