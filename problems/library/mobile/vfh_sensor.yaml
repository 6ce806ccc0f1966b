format_version: 1
name: mobile_vfh_sensor
kind: mobile_plan
description: >
  Vector Field Histogram with a simulated 180-beam, 2 m range sensor through a field of posts.
planners:
  - {id: mobile.vfh, options: {sensor_range: 2.0, step: 0.1}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 10]
    obstacles:
      - {disc: {center: [3, 3], radius: 0.5}}
      - {disc: {center: [5, 6], radius: 0.6}}
      - {box: {center: [7, 3.5], size: [1.5, 1.0]}}
      - {disc: {center: [6.5, 8], radius: 0.4}}
  start: [1, 1, 0]
  goal: [9, 9, 0]
expected:
  status: solved
