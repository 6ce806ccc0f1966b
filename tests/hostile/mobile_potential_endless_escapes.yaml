# hostile (limits): a potential field in a U trap with 10^9 steps and random-walk escapes, 1 s limit
format_version: 1
name: hostile_mobile
kind: mobile_plan
description: a differential-drive base among a triangle, a box and a disc
planners:
  - {id: mobile.potential, options: {escape: random_walk, max_steps: 1000000000, max_escapes: 10000}}
time_limit: 1
seed: 0
mobile_plan:
  base: {preset: differential_drive, params: {half_axle: 0.2}}
  world:
    bounds: [0, 0, 10, 8]
    obstacles:
      - {box: {center: [6, 4], size: [0.4, 5]}}
      - {box: {center: [4.8, 6.3], size: [2.8, 0.4]}}
      - {box: {center: [4.8, 1.7], size: [2.8, 0.4]}}
  start: [4.5, 4, 0]
  goal: [9, 4, 0]
