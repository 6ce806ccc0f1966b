format_version: 1
name: mobile_voronoi_corridor
kind: mobile_plan
description: >
  Maximum-clearance path along the generalized Voronoi roadmap through a cluttered corridor.
planners:
  - {id: mobile.voronoi, options: {spacing: 0.1}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 12, 4]
    obstacles:
      - {box: {center: [3, 1.0], size: [1.0, 2.0]}}
      - {box: {center: [6, 3.0], size: [1.0, 2.0]}}
      - {disc: {center: [9, 1.6], radius: 0.6}}
  start: [1, 2, 0]
  goal: [11, 2, 0]
expected:
  status: solved
