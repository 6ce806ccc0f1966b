format_version: 1
name: mobile_trapezoidal_rooms
kind: mobile_plan
description: >
  Exact trapezoidal (vertical) cell decomposition of two rooms joined by a door, with a table.
planners:
  - {id: mobile.trapezoidal}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 6]
    obstacles:
      - {box: {center: [5, 1.25], size: [0.1, 2.5]}}
      - {box: {center: [5, 5.0], size: [0.1, 2.0]}}
      - {box: {center: [2.5, 3.5], size: [1.2, 0.8], yaw: 0.5}}
  start: [1, 1, 0]
  goal: [9, 5, 0]
expected:
  status: solved
