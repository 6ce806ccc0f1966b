format_version: 1
name: cspace_planar2r_disc_box
kind: cspace
description: >
  C-space map of a planar 2R arm (l1 = 1.0 m, l2 = 0.8 m) among a disc and a box, and a
  grid path around the C-obstacles from the stretched pose to a folded one.
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
scene:
  obstacles:
    - {name: disc, type: sphere, radius: 0.25, pose: {position: [1.4, 0.7, 0.0], rpy: [0, 0, 0]}}
    - {name: crate, type: box, size: [0.4, 0.3, 0.2], pose: {position: [-1.0, -0.8, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: cspace.grid, options: {resolution: 180}}
time_limit: 10
seed: 0
cspace:
  joints: [0, 1]
  start: [0.0, 0.0]
  goal: [2.5, -1.0]
expected:
  status: solved
