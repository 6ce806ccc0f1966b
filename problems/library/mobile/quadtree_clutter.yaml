format_version: 1
name: mobile_quadtree_clutter
kind: mobile_plan
description: >
  Adaptive quadtree decomposition (smallest cell 0.05 m) among scattered boxes and discs.
planners:
  - {id: mobile.quadtree, options: {min_cell: 0.05}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 8, 8]
    obstacles:
      - {box: {center: [2, 3], size: [1.0, 1.0], yaw: 0.3}}
      - {box: {center: [5, 2], size: [0.6, 2.0]}}
      - {disc: {center: [4, 5.5], radius: 0.7}}
      - {disc: {center: [6.5, 5], radius: 0.5}}
  start: [0.8, 0.8, 0]
  goal: [7.2, 7.2, 0]
expected:
  status: solved
