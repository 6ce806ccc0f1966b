format_version: 1
name: mobile_car_dubins
kind: mobile_plan
description: >
  A car (bicycle model, forward only) around a wall, Dubins state space with turning radius 0.8 m,
  RRTConnect then simplification; the exact car footprint is checked by FCL.
planners:
  - {id: mobile.ompl.dubins, options: {planner: RRTConnect}}
time_limit: 3
seed: 1
mobile_plan:
  base: {preset: car}
  world:
    bounds: [0, 0, 10, 8]
    obstacles:
      - {box: {center: [5, 3], size: [0.4, 6]}}
  start: [2, 2, 1.5708]
  goal: [8, 2, -1.5708]
  turning_radius: 0.8
expected:
  status: solved
