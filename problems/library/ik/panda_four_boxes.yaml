format_version: 1
name: ik_panda_four_boxes
kind: ik
description: >
  Franka Panda (7 DoF) reaching a pose among four boxes (a table, a back wall, a shelf and a
  post). Numeric IK (damped least squares with restarts) and the casadi/Ipopt NLP with the
  weighted displacement cost and link-sphere collision constraints; both FCL-validated.
robot: panda
scene:
  obstacles:
    - {name: table, type: box, size: [1.0, 1.0, 0.1], pose: {position: [0.5, 0.0, -0.06], rpy: [0, 0, 0]}}
    - {name: wall, type: box, size: [2.0, 0.05, 1.0], pose: {position: [0.0, -0.6, 0.5], rpy: [0, 0, 0]}}
    - {name: shelf, type: box, size: [0.3, 0.3, 0.05], pose: {position: [0.6, 0.4, 0.6], rpy: [0, 0, 0]}}
    - {name: post, type: box, size: [0.1, 0.1, 0.8], pose: {position: [-0.4, 0.3, 0.4], rpy: [0, 0, 0]}}
planners:
  - {id: ik.numeric}
  - {id: ik.nlp}
time_limit: 2
seed: 0
ik:
  target: {position: [0.458, 0.1636, 0.4907], rpy: [-3.0909, -0.1093, 0.4617]}
  position_tolerance: 1.0e-6
  orientation_tolerance: 1.0e-6
expected:
  status: solved
