# hostile (sizes): VFH with 10^8 sectors
format_version: 1
name: hostile_mobile
kind: mobile_plan
description: a differential-drive base among a triangle, a box and a disc
planners:
  - {id: mobile.vfh, options: {n_sectors: 100000000}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive, params: {half_axle: 0.2}}
  world:
    bounds: [0, 0, 10, 8]
    obstacles:
      - {polygon: [[1, 1], [2, 1], [2, 3]]}
      - {box: {center: [5, 4], size: [1, 2], yaw: 0.3}}
      - {disc: {center: [8, 2], radius: 0.5}}
  start: [0.5, 0.5, 0]
  goal: [9, 7, 1.57]
