# hostile (numbers): a fractional line step count
format_version: 1
name: hostile_ik
kind: ik
description: planar 2R reaching a point
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
planners:
  - {id: ik.analytic}
time_limit: 2
seed: 0
ik:
  line: {start: {position: [1.2, 0.6, 0.0], rpy: [0, 0, 0]}, end: {position: [1.0, 0.8, 0.0], rpy: [0, 0, 0]}, steps: 20.0}
  position_only: true
  current: [1.2, -1.0]
  weights: [2.0, 1.0]
