format_version: 1
name: cspace_planar3r_slice
kind: cspace
description: >
  A 2-joint slice (joints 1 and 2, joint 3 fixed at 1 rad) of a planar 3R arm's C-space
  with two discs; the map only, validated by FCL spot checks.
robot: {name: planar3r, params: {l1: 1.0, l2: 0.8, l3: 0.5}}
scene:
  obstacles:
    - {name: disc_a, type: sphere, radius: 0.3, pose: {position: [1.5, 0.5, 0.0], rpy: [0, 0, 0]}}
    - {name: disc_b, type: sphere, radius: 0.2, pose: {position: [-0.6, 1.2, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: cspace.grid, options: {resolution: 120}}
time_limit: 10
seed: 0
cspace:
  joints: [0, 1]
  fixed: [0.0, 0.0, 1.0]
expected:
  status: solved
