format_version: 1
name: ik_planar3r_heading_weighted
kind: ik
description: >
  Planar 3R arm (1 m links) reaching (1.9534, 1.9972) with heading φ = 0.7 rad (the notes'
  (x, y, φ) problem): the two closed-form solutions, chosen by F = 3|Δθ1| + 2|Δθ2| + 1|Δθ3|
  from the home configuration.
robot: planar3r
planners:
  - {id: ik.analytic}
  - {id: ik.numeric}
time_limit: 2
seed: 0
ik:
  target: {position: [1.9534, 1.9972, 0.0], rpy: [0.0, 0.0, 0.7]}
  weights: [3.0, 2.0, 1.0]
expected:
  status: solved
