# defect: a cspace problem (real kind, problems/kinds/cspace.py) whose start has 3 values for a 2-joint arm
format_version: 1
name: cspace_bad_start
kind: cspace
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
scene:
  obstacles:
    - {name: disc, type: sphere, radius: 0.25, pose: {position: [1.4, 0.7, 0.0], rpy: [0, 0, 0]}}
planners:
  - {id: cspace.grid, options: {resolution: 36}}
cspace:
  joints: [0, 1]
  start: [0.0, 0.0, 0.0]
  goal: [2.5, -1.0]
