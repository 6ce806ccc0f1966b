# defect: the box has 2 dimensions (a box needs [x, y, z])
world:
  collision_objects:
    - id: table
      primitives:
        - type: box
          dimensions: [1.0, 0.5]
      primitive_poses:
        - position: [0.5, 0.0, -0.2]
          orientation: [0, 0, 0, 1]
