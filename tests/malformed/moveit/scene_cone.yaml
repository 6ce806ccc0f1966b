# defect: a cone primitive (motionkit has no cone shape)
world:
  collision_objects:
    - id: funnel
      primitives:
        - type: cone
          dimensions: [0.3, 0.1]
      primitive_poses:
        - position: [0.5, 0.0, 0.2]
          orientation: [0, 0, 0, 1]
