format_version: 1
name: ik_ur5_table
kind: ik
description: >
  UR5 (URDF model, tool0 frame) reaching over a table that fills the half-space below its
  base: closed-form branches whose elbow dips under the table are rejected with the contact
  pair named; numeric and NLP (collision constraints on link spheres) solve the same pose.
robot: ur5
scene:
  obstacles:
    - {name: table, type: box, size: [2.0, 2.0, 0.1], pose: {position: [0.0, 0.0, -0.07], rpy: [0, 0, 0]}}
planners:
  - {id: ik.analytic}
  - {id: ik.numeric}
  - {id: ik.nlp}
time_limit: 2
seed: 0
ik:
  target: {position: [0.5748, 0.2921, 0.3278], rpy: [-3.1131, 0.0066, -1.4707]}
  current: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
expected:
  status: solved
