format_version: 1
name: traj_craig_cubic_example
kind: trajectory
description: >
  Craig, Introduction to Robotics, Example 7.1: one joint from 15 deg to 75 deg in 3 s,
  cubic rest-to-rest (a0 = 15, a1 = 0, a2 = 20, a3 = -4.44 deg). Also timed by Ruckig
  rest-to-rest under 30 deg/s and 40 deg/s^2 for comparison.
planners:
  - {id: traj.cubic, options: {time_scaling: none}}
  - {id: traj.quintic, options: {time_scaling: none}}
  - {id: traj.ruckig}
time_limit: 5
seed: 0
trajectory:
  units: deg
  waypoints: [[15.0], [75.0]]
  times: [0.0, 3.0]
  limits: {velocity: 40.0, acceleration: 41.0}
expected:
  status: solved
  figures:
    violations: {value: 0, abs_tol: 0}
  planners:
    traj.cubic: {figures: {duration_s: {value: 3.0, abs_tol: 1.0e-12}}}
    traj.quintic: {figures: {duration_s: {value: 3.0, abs_tol: 1.0e-12}}}
