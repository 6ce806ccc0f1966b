format_version: 1
name: traj_toppra_ur5_path
kind: time_parameterization
description: >
  UR5 geometric path through six joint-space waypoints, timed by TOPP-RA (Interpolation
  discretization, 100 gridpoints) with 1 rad/s and 2 rad/s^2, verified exactly between
  gridpoints and repaired when it overshoots; Ruckig stop-at-every-via for comparison.
robot: ur5
planners:
  - {id: traj.toppra, options: {gridpoints: 100}}
  - {id: traj.stop_at_vias}
time_limit: 5
seed: 0
time_parameterization:
  waypoints:
    - [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
    - [0.4, -1.2, 1.3, -1.7, -1.4, 0.3]
    - [0.8, -1.0, 0.9, -1.5, -1.2, 0.6]
    - [1.0, -1.3, 1.2, -1.2, -1.5, 0.2]
    - [0.6, -1.6, 1.6, -1.0, -1.7, -0.2]
    - [0.2, -1.8, 1.9, -1.4, -1.6, 0.0]
  limits: {velocity: 1.0, acceleration: 2.0}
expected:
  status: solved
  figures:
    violations: {value: 0, abs_tol: 0}
    max_acceleration_ratio: {max: 1.000001}
    max_velocity_ratio: {max: 1.000001}
