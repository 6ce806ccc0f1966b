format_version: 1
name: ik_puma560_unreachable
kind: ik
description: >
  A pose 1.5 m from the PUMA 560 shoulder, beyond its 0.87 m reach: the closed form reports
  status infeasible with the reason "out of reach" (no exception), the numeric solver fails.
robot: puma560
planners:
  - {id: ik.analytic}
time_limit: 1
seed: 0
ik:
  target: {position: [1.5, 0.0, 0.2], rpy: [0.0, 0.0, 0.0]}
expected:
  status: infeasible
