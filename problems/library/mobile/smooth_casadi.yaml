format_version: 1
name: mobile_smooth_casadi
kind: mobile_plan
description: >
  A Voronoi path smoothed by casadi/Ipopt into a unicycle trajectory with v ≤ 0.6 m/s and curvature
  ≤ 2.5 1/m, each knot kept within the clearance corridor of the reference.
planners:
  - {id: mobile.casadi_smooth, options: {base_planner: mobile.voronoi, v_max: 0.6, kappa_max: 2.5, n_intervals: 50}}
time_limit: 10
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 6]
    obstacles:
      - {box: {center: [4, 2], size: [1, 4]}}
      - {box: {center: [7, 4.5], size: [1, 3]}}
  start: [1, 1, 0]
  goal: [9, 1.5, 0]
expected:
  status: solved
