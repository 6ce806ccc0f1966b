# hostile (numbers): an obstacle radius as text
format_version: 1
name: hostile_ik
kind: ik
description: planar 2R reaching a point
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
scene:
  obstacles:
    - {name: ball, type: sphere, radius: "0.1", pose: {position: [-1, -1, 0], rpy: [0, 0, 0]}}
planners:
  - {id: ik.analytic}
time_limit: 2
seed: 0
ik:
  target: {position: [1.2, 0.6, 0.0], rpy: [0.0, 0.0, 0.0]}
  position_only: true
  current: [1.2, -1.0]
  weights: [2.0, 1.0]
