format_version: 1
name: ik_planar2r_collision_rejects_nearest
kind: ik
description: >
  The same 2R reach, with a disc where the elbow of the nearest (elbow-up) solution would be:
  that solution is rejected with its contact pair named, and the elbow-down one is selected.
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
scene:
  obstacles:
    - {name: disc, type: sphere, radius: 0.15, pose: {position: [0.45, 0.89, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: ik.analytic}
time_limit: 2
seed: 0
ik:
  target: {position: [1.2, 0.6, 0.0], rpy: [0.0, 0.0, 0.0]}
  position_only: true
  current: [1.2, -1.0]
  weights: [2.0, 1.0]
expected:
  status: solved
  figures:
    accepted: {value: 1, abs_tol: 0}
