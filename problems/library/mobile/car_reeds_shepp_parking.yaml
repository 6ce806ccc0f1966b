format_version: 1
name: mobile_car_reeds_shepp_parking
kind: mobile_plan
description: >
  Parallel parking between two parked cars with Reeds-Shepp curves (forward and reverse), turning
  radius 0.6 m.
planners:
  - {id: mobile.ompl.reeds_shepp, options: {planner: RRTConnect}}
time_limit: 3
seed: 0
mobile_plan:
  base: {preset: car}
  world:
    bounds: [0, 0, 8, 4]
    obstacles:
      - {box: {center: [2.4, 0.4], size: [1.4, 0.6]}}
      - {box: {center: [5.6, 0.4], size: [1.4, 0.6]}}
  start: [1.0, 2.5, 0.0]
  goal: [3.6, 0.45, 0.0]
  turning_radius: 0.6
  clearance_margin: 0.01
expected:
  status: solved
