# A valid mk_test_reach problem for the Panda whose scene comes from a MoveIt PlanningScene
# (tests/data/moveit/small_scene.yaml) plus one obstacle listed here.
format_version: 1
name: reach_moveit
kind: mk_test_reach
robot: panda
scene:
  moveit: ../moveit/small_scene.yaml
  obstacles:
    - {name: wall, type: box, size: [0.05, 2.0, 2.0], pose: {position: [-0.8, 0.0, 0.5], rpy: [0, 0, 0]}}
planners:
  - {id: mk_test.check_start}
mk_test_reach:
  start: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
