format_version: 1
name: traj_quintic_spline_3dof
kind: trajectory
description: >
  Three joints through four waypoints with no times given: per-segment trapezoid times,
  then cubic (Craig heuristic), clamped cubic spline (C2) and quintic segments, each
  slowed down uniformly just enough to meet 1.5 rad/s, 4 rad/s^2 and 40 rad/s^3.
planners:
  - {id: traj.cubic, options: {via_velocities: spline}}
  - {id: traj.quintic}
  - {id: traj.ruckig_blend}
time_limit: 5
seed: 0
trajectory:
  waypoints: [[0.0, 0.5, -0.5], [1.0, 0.2, 0.3], [0.4, -0.6, 0.8], [-0.3, 0.1, 0.0]]
  limits: {velocity: 1.5, acceleration: 4.0, jerk: 40.0}
expected:
  status: solved
  figures:
    violations: {value: 0, abs_tol: 0}
