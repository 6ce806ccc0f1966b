format_version: 1
name: mobile_unicycle_control
kind: mobile_plan
description: >
  Control-based planning (OMPL oc.RRT) with the unicycle model of a differential drive,
  v ∈ [-0.2, 0.5] m/s, |ω| ≤ 1.5 rad/s; the goal region has radius 0.3 (SE2 distance).
planners:
  - {id: mobile.ompl.control}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 6, 6]
    obstacles:
      - {box: {center: [3, 3], size: [1, 1]}}
  start: [1, 1, 0]
  goal: [5, 5, 1.0]
expected:
  status: solved
