format_version: 1
name: traj_panda_jerk_limited_vias
kind: trajectory
description: >
  Franka Panda through five joint-space waypoints, time-optimal with velocity, acceleration
  and jerk limits and without stopping at the vias (chained Ruckig segments with optimized
  via states), against the stop-at-every-via chain. Joint limits from the robot model, jerk
  limits lowered to 50 rad/s^3 to make jerk matter.
robot: panda
planners:
  - {id: traj.ruckig_blend}
  - {id: traj.stop_at_vias}
time_limit: 5
seed: 0
trajectory:
  waypoints:
    - [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    - [0.5, -0.3, 0.3, -2.0, 0.2, 1.9, 0.4]
    - [0.9, 0.1, 0.1, -1.5, -0.3, 2.2, 1.0]
    - [0.2, 0.3, -0.4, -1.8, 0.4, 1.6, 0.2]
    - [-0.4, -0.5, -0.2, -2.4, 0.1, 1.3, 0.9]
  limits: {jerk: 50.0}
  check_collisions: true
expected:
  status: solved
  figures:
    violations: {value: 0, abs_tol: 0}
    max_via_deviation: {max: 1.0e-6}
  planners:
    traj.stop_at_vias: {figures: {duration_s: {value: 3.0310, abs_tol: 1.0e-3}}}
    traj.ruckig_blend: {figures: {duration_s: {max: 2.75}}}
