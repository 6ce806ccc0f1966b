format_version: 1
name: mobile_come_here
kind: mobile_plan
description: >
  "Design a robot that comes to you when you say Come Here": a differential-drive base in the living
  room of a three-room apartment (doors, sofa, table, bed, cupboard), the person (a 0.25 m disc) in the
  bedroom, the goal 0.7 m in front of them. planners/mobile/come_here.py runs the same scene with the
  controller, odometry and its uncertainty ellipse and draws the figure.
planners:
  - {id: mobile.visibility}
  - {id: mobile.voronoi}
  - {id: mobile.wavefront}
  - {id: mobile.trapezoidal}
  - {id: mobile.bug2}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 12, 8]
    obstacles:
      - {box: {center: [6.0, 1.5], size: [0.1, 3.0]}}
      - {box: {center: [6.0, 6.5], size: [0.1, 3.0]}}
      - {box: {center: [7.0, 4.5], size: [2.0, 0.1]}}
      - {box: {center: [10.5, 4.5], size: [3.0, 0.1]}}
      - {box: {center: [2.0, 6.8], size: [2.0, 0.8]}}
      - {box: {center: [3.0, 3.5], size: [1.2, 1.2], yaw: 0.4}}
      - {box: {center: [10.8, 7.3], size: [2.0, 1.2]}}
      - {box: {center: [9.5, 1.2], size: [1.0, 1.0]}}
      - {disc: {center: [10.3, 6.3], radius: 0.25}}
  start: [1.0, 1.0, 0.0]
  goal: [9.6, 6.3, 0.0]
expected:
  status: solved
