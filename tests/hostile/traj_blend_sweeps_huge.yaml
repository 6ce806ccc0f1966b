# hostile (limits): 10^12 sweeps of the via search
format_version: 1
name: hostile_traj
kind: trajectory
description: two joints through three waypoints
planners:
  - {id: traj.ruckig_blend, options: {max_sweeps: 1000000000000}}
time_limit: 5
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [0.5, 1.0], [1.0, 0.0]]
  limits: {velocity: 1.0, acceleration: 2.0}
