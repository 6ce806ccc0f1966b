# A MoveIt PlanningScene (world.collision_objects, frame panda_link0) written for motionkit's
# arm_plan examples: a table in front of the Panda with a post and a crate on it.
name: panda_table
robot_model_name: panda
world:
  collision_objects:
    - id: table
      header: {frame_id: panda_link0}
      primitives:
        - {type: box, dimensions: [0.8, 1.2, 0.04]}
      primitive_poses:
        - {position: [0.6, 0.0, 0.18], orientation: [0, 0, 0, 1]}
    - id: post
      header: {frame_id: panda_link0}
      primitives:
        - {type: cylinder, dimensions: [0.5, 0.04]}
      primitive_poses:
        - {position: [0.5, 0.0, 0.45], orientation: [0, 0, 0, 1]}
    - id: crate
      header: {frame_id: panda_link0}
      primitives:
        - {type: box, dimensions: [0.2, 0.2, 0.2]}
      primitive_poses:
        - {position: [0.55, -0.35, 0.3], orientation: [0, 0, 0.3826834, 0.9238795]}
