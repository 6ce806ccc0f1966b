# A small mobile_plan problem (section schema: problems/kinds/mobile_plan.py) for the CLI's 2-D plot test.
format_version: 1
name: mobile_demo
kind: mobile_plan
planners: [{id: mobile.visibility}]
scene:
  obstacles:
    - {name: post, type: box, size: [0.5, 0.5, 1.0], pose: {position: [3, 3, 0.5], rpy: [0, 0, 0.4]}}
mobile_plan:
  base: {preset: differential_drive, params: {half_axle: 0.2}}
  world:
    bounds: [0, 0, 10, 8]
    obstacles:
      - {polygon: [[1, 1], [2, 1], [2, 3]]}
      - {disc: {center: [8, 2], radius: 0.5}}
  start: [0.5, 0.5, 0]
  goal: [9, 7, 1.57]
