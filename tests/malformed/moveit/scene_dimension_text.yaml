# defect: a sphere radius given as text
world:
  collision_objects:
    - id: ball
      primitives:
        - type: sphere
          dimensions: [large]
      primitive_poses:
        - position: [0.5, 0.0, 0.2]
          orientation: [0, 0, 0, 1]
