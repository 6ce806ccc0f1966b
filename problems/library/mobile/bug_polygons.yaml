format_version: 1
name: mobile_bug_polygons
kind: mobile_plan
description: >
  Bug1 (full circumnavigation, leave at the closest point) and Bug2 (m-line) on exact polygons.
planners:
  - {id: mobile.bug1}
  - {id: mobile.bug2}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 10]
    obstacles:
      - {box: {center: [5, 5], size: [2, 2]}}
      - {polygon: [[6, 1], [9, 1], [9, 4], [8, 4], [8, 2], [6, 2]]}
      - {box: {center: [2.5, 7], size: [1, 3], yaw: 0.3}}
  start: [1, 1, 0]
  goal: [9, 9, 0]
expected:
  status: solved
