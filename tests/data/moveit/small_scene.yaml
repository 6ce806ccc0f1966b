# A small MoveIt PlanningScene in the MotionBenchMaker layout, written for motionkit's tests.
# Expected obstacles (robot base frame panda_link0 = world, see fixed_frame_transforms):
#   table       box [1.0, 0.8, 0.04] at (0.6, 0, 0.2), yawed 90 deg (quaternion [0, 0, 0.7071, 0.7071])
#   can         cylinder height 0.12, radius 0.03 at (0.5, 0.2, 0.28)
#   ball        sphere r 0.05 at (0.3, -0.3, 0.6) (pose as mappings)
#   shelf/0, shelf/1  two boards of one object placed by its pose (0.0, 0.7, 0.0) + primitive poses
#   wedge       a tetrahedron mesh at (0.2, 0.0, 1.0)
robot_model_name: panda
name: ""
fixed_frame_transforms:
  - transform:
      translation: [0, 0, 0]
      rotation: [0, 0, 0, 1]
    child_frame_id: world
world:
  collision_objects:
    - id: table
      primitives:
        - type: box
          dimensions: [1.0, 0.8, 0.04]
      primitive_poses:
        - position: [0.6, 0.0, 0.2]
          orientation: [0, 0, 0.7071067811865476, 0.7071067811865476]
    - id: can
      header: {frame_id: world}
      primitives:
        - type: cylinder
          dimensions: [0.12, 0.03]
      primitive_poses:
        - position: [0.5, 0.2, 0.28]
          orientation: [0, 0, 0, 1]
    - id: ball
      header: {frame_id: panda_link0}
      primitives:
        - type: sphere
          dimensions: [0.05]
      primitive_poses:
        - position: {x: 0.3, y: -0.3, z: 0.6}
          orientation: {x: 0, y: 0, z: 0, w: 1}
    - id: shelf
      pose:
        position: [0.0, 0.7, 0.0]
        orientation: [0, 0, 0, 1]
      primitives:
        - type: box
          dimensions: [0.6, 0.3, 0.02]
        - type: box
          dimensions: [0.6, 0.3, 0.02]
      primitive_poses:
        - position: [0.0, 0.0, 0.3]
          orientation: [0, 0, 0, 1]
        - position: [0.0, 0.0, 0.6]
          orientation: [0, 0, 0, 1]
    - id: wedge
      meshes:
        - vertices: [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]
          triangles:
            - vertex_indices: [0, 2, 1]
            - vertex_indices: [0, 1, 3]
            - vertex_indices: [0, 3, 2]
            - vertex_indices: [1, 2, 3]
      mesh_poses:
        - position: [0.2, 0.0, 1.0]
          orientation: [0, 0, 0, 1]
