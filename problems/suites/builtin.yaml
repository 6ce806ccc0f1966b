name: builtin
description: >-
  Every problem of the built-in library (problems/library/<area>/*.yaml), each with the
  planners its file names. `motionkit compare builtin --out report/` runs it.
problems:
  - "**/*.yaml"
# Answers that depend on timing (a search that stops on a time budget, or an anytime
# optimizer that keeps improving until its time runs out): regress checks them loosely
# instead of failing at random on a busy machine.
volatile:
  - traj.ruckig_blend
  - arm.ompl.rrt_star
  - arm.ompl.informed_rrt_star
  - arm.ompl.bit_star
  - arm.ompl.prm_star
  - arm.ompl.aorrtc
