name: builtin
description: >-
  Every problem of the built-in library (problems/library/<area>/*.yaml), each with the
  planners its file names. `motionkit compare builtin --out report/` runs it.
problems:
  - "**/*.yaml"
# Answers that depend on timing (a search that stops on a time budget): regress checks them
# loosely instead of failing at random on a busy machine.
volatile:
  - traj.ruckig_blend
