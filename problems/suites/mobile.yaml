name: mobile
description: Mobile-base planners, each on its own map (bug, potential field, roadmaps, cell decompositions, car-like, control).
problems:
  - "mobile/*.yaml"
