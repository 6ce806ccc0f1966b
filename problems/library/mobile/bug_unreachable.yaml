format_version: 1
name: mobile_bug_unreachable
kind: mobile_plan
description: >
  The goal sits inside a closed square ring of four walls: Bug1 and Bug2 both follow the ring back to where they
  hit it and report the goal unreachable (status infeasible).
planners:
  - {id: mobile.bug1}
  - {id: mobile.bug2}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 10]
    obstacles:
      - {box: {center: [5.0, 3.25], size: [4.0, 0.5]}}
      - {box: {center: [5.0, 6.75], size: [4.0, 0.5]}}
      - {box: {center: [3.25, 5.0], size: [0.5, 4.0]}}
      - {box: {center: [6.75, 5.0], size: [0.5, 4.0]}}
  start: [1, 1, 0]
  goal: [5, 5, 0]
expected:
  status: infeasible
