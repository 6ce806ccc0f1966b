format_version: 1
name: mobile_wavefront_grid
kind: mobile_plan
description: >
  Wavefront (BFS distance transform) on an occupancy grid given as text rows (1 m cells), 4- and
  8-connected; a small omni base.
planners:
  - {id: mobile.wavefront, options: {connectivity: 4}}
  - {id: mobile.wavefront, options: {connectivity: 8}}
time_limit: 5
seed: 0
mobile_plan:
  base: {preset: omni_three_swedish, params: {radius: 0.1}}
  world:
    grid:
      resolution: 1.0
      rows:
        - "............"
        - ".####......."
        - "....#..####."
        - "....#.....#."
        - "..###.....#."
        - "......##..#."
        - "......#....."
        - "............"
  start: [0.5, 0.5, 0]
  goal: [11.5, 7.5, 0]
expected:
  status: solved
