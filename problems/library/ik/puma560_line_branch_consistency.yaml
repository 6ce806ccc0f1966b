format_version: 1
name: ik_puma560_line_branch_consistency
kind: ik
description: >
  A 25-pose Cartesian line for the PUMA 560 that passes near a wrist singularity. Solved pose
  by pose with the nearest-solution rule (ik.analytic, weights favouring distal moves) the
  wrist flips branch and joints jump by up to 2.5 rad; the path-consistent IK (layered graph,
  shortest path) keeps every joint step below 0.3 rad.
robot: puma560
planners:
  - {id: ik.analytic}
  - {id: ik.path}
time_limit: 2
seed: 0
ik:
  line:
    start: {position: [0.0313, -0.3549, 0.7839], rpy: [-0.1524, -0.0693, -0.0287]}
    end: {position: [0.228, -0.6707, 0.4326], rpy: [1.7169, -0.1196, 0.3925]}
    steps: 25
  current: [1.224, 2.156, -1.912, 0.305, -0.384, -1.549]
  max_joint_step: 0.3
expected:
  status: solved
  planners:
    ik.path:
      figures:
        largest_step_rad: {max: 0.3}
    ik.analytic:
      figures:
        largest_step_rad: {min: 1.0}
