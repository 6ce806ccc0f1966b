format_version: 1
name: mobile_visibility_two_boxes
kind: mobile_plan
description: >
  Shortest path of a differential-drive base between two rotated boxes: full and reduced (tangent)
  visibility graphs over the obstacles grown by the footprint radius; both give the same length.
planners:
  - {id: mobile.visibility, options: {reduced: true}}
  - {id: mobile.visibility, options: {reduced: false}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 8]
    obstacles:
      - {box: {center: [3.5, 3.0], size: [1.5, 3.0], yaw: 0.3}}
      - {box: {center: [6.5, 5.0], size: [2.0, 1.2], yaw: -0.4}}
  start: [1, 1, 0]
  goal: [9, 7, 1.57]
expected:
  status: solved
