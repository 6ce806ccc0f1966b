# defect: an arm_plan problem (real kind, problems/kinds/arm_plan.py) whose MoveIt request file does not exist
format_version: 1
name: arm_plan_missing_request
kind: arm_plan
robot: panda
scene:
  moveit: ../data/moveit/small_scene.yaml
planners:
  - {id: arm.rrt_connect}
arm_plan:
  moveit_request: no_such_request.yaml
