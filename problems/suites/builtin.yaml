name: builtin
description: >-
  Every problem of the built-in library (problems/library/<area>/*.yaml), each with the
  planners its file names. `motionkit compare builtin --out report/` runs it.
problems:
  - "**/*.yaml"
