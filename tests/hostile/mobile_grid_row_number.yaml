# hostile (numbers): a grid row as a number
format_version: 1
name: hostile_mobile
kind: mobile_plan
description: a differential-drive base among a triangle, a box and a disc
planners:
  - {id: mobile.visibility}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive, params: {half_axle: 0.2}}
  world:
    bounds: [0, 0, 10, 8]
    grid: {rows: ["....", 1234, "...."], resolution: 1.0}
  start: [0.5, 0.5, 0]
  goal: [9, 7, 1.57]
