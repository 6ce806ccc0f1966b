# hostile (options): zero cells per joint
format_version: 1
name: hostile_cspace
kind: cspace
description: C-space map of a planar 2R arm around a disc
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
scene:
  obstacles:
    - {name: disc, type: sphere, radius: 0.25, pose: {position: [1.4, 0.7, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: cspace.grid, options: {resolution: 0}}
time_limit: 10
seed: 0
cspace:
  joints: [0, 1]
  start: [0.0, 0.0]
  goal: [2.5, -1.0]
