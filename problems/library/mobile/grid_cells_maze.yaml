format_version: 1
name: mobile_grid_cells_maze
kind: mobile_plan
description: >
  Approximate cell decomposition (uniform 0.1 m cells, a cell is free only if entirely free) through
  a three-wall maze, 8-connected Dijkstra.
planners:
  - {id: mobile.grid_cells, options: {cell: 0.1}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: differential_drive}
  world:
    bounds: [0, 0, 10, 10]
    obstacles:
      - {box: {center: [3.25, 5.0], size: [0.5, 6.0]}}
      - {box: {center: [6.25, 3.0], size: [0.5, 6.0]}}
      - {box: {center: [6.5, 7.25], size: [5.0, 0.5]}}
  start: [1, 1, 0]
  goal: [9, 9, 0]
expected:
  status: solved
