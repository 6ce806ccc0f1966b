# a PlanningScene with its world misspelt: refused, not read as empty
name: misspelt
wrold:
  collision_objects:
    - id: box
      primitives: [{type: box, dimensions: [0.1, 0.1, 0.1]}]
      primitive_poses: [{position: [0.5, 0, 0.2], orientation: [0, 0, 0, 1]}]
