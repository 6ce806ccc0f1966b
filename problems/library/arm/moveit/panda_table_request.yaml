# A MoveIt MotionPlanRequest written for motionkit's arm_plan examples: from the Panda's home
# pose to either of two goals (two goal_constraints entries: a goal set).
group_name: panda_arm
planner_id: RRTConnect
allowed_planning_time: 5.0
start_state:
  joint_state:
    name: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7,
           panda_finger_joint1, panda_finger_joint2]
    position: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.04, 0.04]
goal_constraints:
  - joint_constraints:
      - {joint_name: panda_joint1, position: -0.771}
      - {joint_name: panda_joint2, position: 0.669}
      - {joint_name: panda_joint3, position: -0.064}
      - {joint_name: panda_joint4, position: -1.002}
      - {joint_name: panda_joint5, position: -0.231}
      - {joint_name: panda_joint6, position: 1.515}
      - {joint_name: panda_joint7, position: -0.296}
  - joint_constraints:
      - {joint_name: panda_joint1, position: 0.283}
      - {joint_name: panda_joint2, position: 0.456}
      - {joint_name: panda_joint3, position: 0.451}
      - {joint_name: panda_joint4, position: -1.835}
      - {joint_name: panda_joint5, position: -0.402}
      - {joint_name: panda_joint6, position: 2.858}
      - {joint_name: panda_joint7, position: 0.956}
