# defect: the second planner accepts only problems of another kind (mk_test_other)
format_version: 1
name: reach_valid
kind: mk_test_reach
description: a planar 2R arm whose start must be collision-free among four obstacles
robot: {name: planar2r, params: {l1: 1.0, l2: 0.8}}
scene:
  obstacles:
    - {name: post, type: box, size: [0.2, 0.2, 0.5], pose: {position: [0.0, 1.2, 0.0], rpy: [0.0, 0.0, 0.3]}}
    - {name: ball, type: sphere, radius: 0.15, pose: {position: [-1.0, -1.0, 0.0], quaternion: [0, 0, 0, 1]}}
    - name: pipe
      type: cylinder
      radius: 0.05
      length: 1.0
      pose: {position: [1.5, -1.0, 0.0], rpy: [0, 0, 0]}
    - name: rod
      type: capsule
      radius: 0.05
      length: 0.4
      pose: {position: [-1.5, 0.5, 0.0], rpy: [1.5707963267948966, 0, 0]}
planners:
  - id: mk_test.check_start
    options: {gain: 2.0}
  - id: mk_test.other_kind_only
time_limit: 1.0
seed: 7
expected: {status: solved}
mk_test_reach:
  start: [0.0, 0.5]
  target: {position: [1.0, 0.5, 0.0], rpy: [0.0, 0.0, 0.0]}
