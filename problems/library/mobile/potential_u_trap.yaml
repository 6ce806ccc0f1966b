format_version: 1
name: mobile_potential_u_trap
kind: mobile_plan
description: >
  A U-shaped obstacle facing the start traps the gradient descent in a local minimum; the planner
  reports it (stats.local_minima) and escapes along the wavefront navigation function.
planners:
  - {id: mobile.potential, options: {resolution: 0.05, escape: wavefront}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 10]
    obstacles:
      - {polygon: [[4, 3], [6.5, 3], [6.5, 7], [4, 7], [4, 6.5], [6, 6.5], [6, 3.5], [4, 3.5]]}
  start: [2, 5, 0]
  goal: [9, 5, 0]
expected:
  status: solved
