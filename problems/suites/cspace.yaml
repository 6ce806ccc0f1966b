name: cspace
description: Configuration-space maps and grid paths.
problems:
  - "cspace/*.yaml"
