format_version: 1
name: traj_min_jerk_min_time_4dof
kind: trajectory
description: >
  Four joints through five waypoints with v = 1 rad/s, a = 3 rad/s^2, j = 20 rad/s^3:
  minimum-jerk (HiGHS QP on Bernstein coefficients, limits on a 20-point grid per segment,
  bisection on the total time), minimum-time with jerk limits (casadi/Ipopt multiple
  shooting warm-started from the Ruckig blend), and the Ruckig blend itself.
planners:
  - {id: traj.min_jerk}
  - {id: traj.min_jerk, options: {cost: snap}}
  - {id: traj.min_time, options: {intervals: 12}}
  - {id: traj.ruckig_blend}
time_limit: 5
seed: 0
trajectory:
  waypoints:
    - [0.0, 0.0, 0.0, 0.0]
    - [0.8, -0.4, 0.5, 0.2]
    - [1.2, 0.3, -0.2, 0.6]
    - [0.5, 0.9, 0.4, -0.3]
    - [0.0, 0.2, 1.0, 0.0]
  limits: {velocity: 1.0, acceleration: 3.0, jerk: 20.0}
expected:
  status: solved
  figures:
    violations: {value: 0, abs_tol: 0}
  planners:
    traj.min_time: {figures: {duration_s: {max: 3.92}}}
    traj.ruckig_blend: {figures: {duration_s: {max: 3.95}}}   # stop-at-every-via: 5.03 s
