format_version: 1
name: ik_puma560_eight_solutions
kind: ik
description: >
  A PUMA 560 pose with all eight closed-form branches (shoulder × elbow × wrist) inside the
  joint limits; with the 2π copies of joints 4 and 6 that fit their ±266°-type ranges there are
  more configurations than branches. Selected by the weighted cost from home.
robot: puma560
planners:
  - {id: ik.analytic}
  - {id: ik.analytic, options: {within_limits: false}}
time_limit: 2
seed: 0
ik:
  target: {position: [0.2624, -0.8317, 0.0923], rpy: [0.2298, 0.4752, 0.66]}
  position_tolerance: 1.0e-6
  orientation_tolerance: 1.0e-6
expected:
  status: solved
  figures:
    accepted: {min: 8}
