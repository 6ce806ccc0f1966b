format_version: 1
name: traj_panda_toppra_torque
kind: time_parameterization
description: >
  Franka Panda along a three-waypoint joint path timed by TOPP-RA with the model's velocity
  and acceleration limits plus joint torque limits (inverse dynamics by pinocchio),
  lowered so that torque binds: the motion takes about 1.05 s instead of 0.77 s. Torques
  are verified on 1 kHz samples.
robot: panda
planners:
  - {id: traj.toppra, options: {gridpoints: 100}}
time_limit: 5
seed: 0
time_parameterization:
  waypoints:
    - [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    - [0.5, -0.3, 0.3, -2.0, 0.2, 1.9, 0.4]
    - [0.9, 0.1, 0.1, -1.5, -0.3, 2.2, 1.0]
  torque_limits: [8.0, 38.0, 9.3, 26.5, 1.0, 3.2, 0.5]
expected:
  status: solved
  figures:
    violations: {value: 0, abs_tol: 0}
    max_torque_ratio: {max: 1.000001}
    duration_s: {min: 1.0, max: 1.6}
