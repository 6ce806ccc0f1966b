format_version: 1
name: ik_planar2r_elbow_choice
kind: ik
description: >
  Planar 2R arm (l1 = 1.0 m, l2 = 0.8 m) reaching the point (1.2, 0.6). Both elbow branches
  are returned; the weighted cost F = 2|Δθ1| + 1|Δθ2| from the current configuration
  (1.2, -1.0) picks the elbow-up branch, which barely moves the heavy shoulder.
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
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
    accepted: {value: 2, abs_tol: 0}
