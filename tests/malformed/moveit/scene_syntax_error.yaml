# defect: YAML syntax error (an unclosed flow mapping on line 9)
world:
  collision_objects:
    - id: table
      primitives:
        - type: box
          dimensions: [1.0, 0.5, 0.1]
      primitive_poses:
        - {position: [0.5, 0.0, -0.2], orientation: [0, 0, 0, 1]
