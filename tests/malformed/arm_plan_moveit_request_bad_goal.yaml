# defect: the MoveIt request of this arm_plan problem has a goal joint position given as text
format_version: 1
name: arm_plan_bad_request
kind: arm_plan
robot: panda
scene:
  moveit: ../data/moveit/small_scene.yaml
planners:
  - {id: arm.rrt_connect}
arm_plan:
  moveit_request: moveit/request_bad_goal.yaml
