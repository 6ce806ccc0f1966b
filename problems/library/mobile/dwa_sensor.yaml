format_version: 1
name: mobile_dwa_sensor
kind: mobile_plan
description: >
  Dynamic Window Approach beside the Vector Field Histogram on the field of posts of mobile_vfh_sensor:
  a differential-drive base from rest, v ∈ [0, 0.5] m/s, |ω| ≤ 1.5 rad/s, |dv/dt| ≤ 0.5 m/s²,
  |dω/dt| ≤ 2 rad/s², wheels ≤ 12 rad/s, one (v, ω) per 0.1 s period, 2 s arcs.
planners:
  - {id: mobile.dwa, options: {v_max: 0.5, w_max: 1.5, acc_v: 0.5, acc_w: 2.0, wheel_speed_max: 12.0}}
  - {id: mobile.vfh, options: {sensor_range: 2.0, step: 0.1}}
time_limit: 10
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
