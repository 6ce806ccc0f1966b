format_version: 1
name: traj_lspb_through_vias
kind: trajectory
description: >
  Two joints through three vias with linear segments and parabolic blends (Craig 7.3),
  1 s per segment, blends at 80 % of the acceleration limit; once rounding the vias, once
  through them exactly with pseudo-via points (the problem accepts 0.1 rad of rounding).
planners:
  - {id: traj.lspb, options: {acceleration_fraction: 0.8}}
  - {id: traj.lspb, options: {acceleration_fraction: 1.0, pseudo_vias: true}}
  - {id: traj.cubic, options: {via_velocities: spline}}
time_limit: 5
seed: 0
trajectory:
  waypoints: [[0.0, 0.0], [0.6, 0.3], [0.3, 0.9], [1.2, 0.9], [1.5, 0.0]]
  times: [0.0, 1.0, 2.0, 3.0, 4.0]
  limits: {velocity: 2.0, acceleration: 8.0}
  via_tolerance: 0.1        # the rounded (blended) vias pass within 0.1 rad
expected:
  status: solved
  figures:
    violations: {value: 0, abs_tol: 0}
