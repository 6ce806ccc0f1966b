# defect: the second primitive pose has a zero quaternion
world:
  collision_objects:
    - id: table
      primitives:
        - type: box
          dimensions: [1.0, 0.5, 0.1]
      primitive_poses:
        - position: [0.5, 0.0, -0.2]
          orientation: [0, 0, 0, 1]
    - id: can
      primitives:
        - type: cylinder
          dimensions: [0.2, 0.03]
      primitive_poses:
        - position: [0.5, 0.2, 0.0]
          orientation: [0, 0, 0, 0]
