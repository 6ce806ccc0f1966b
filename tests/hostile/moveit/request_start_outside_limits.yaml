# A small MoveIt MotionPlanRequest in the MotionBenchMaker layout, written for motionkit's tests.
# Start: panda_joint4 = 0.5 rad, above its upper limit -0.0698 rad; goal: 7 arm joints, joint 5 on its upper limit.
start_state:
  joint_state:
    name: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7, panda_finger_joint1, panda_finger_joint2]
    position: [0, -0.785, 0, 0.5, 0, 1.571, 0.785, 0.035, 0.035]
goal_constraints:
  - joint_constraints:
      - {joint_name: panda_joint1, position: 0.5}
      - {joint_name: panda_joint2, position: -0.3}
      - {joint_name: panda_joint3, position: 0.1}
      - {joint_name: panda_joint4, position: -2.0, tolerance_above: 0.01, tolerance_below: 0.02}
      - {joint_name: panda_joint5, position: 2.8973}
      - {joint_name: panda_joint6, position: 1.8}
      - {joint_name: panda_joint7, position: 0.3}
planner_id: RRTConnectkConfigDefault
group_name: panda_arm
num_planning_attempts: 1
allowed_planning_time: 5
