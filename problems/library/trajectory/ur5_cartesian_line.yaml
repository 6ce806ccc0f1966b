format_version: 1
name: traj_ur5_cartesian_line
kind: time_parameterization
description: >
  UR5 end effector on a straight 20 cm line with a 0.5 rad orientation change (SLERP),
  40 poses tracked by damped-least-squares IK from the start configuration (joint-jump
  check), then timed by TOPP-RA under 1 rad/s and 2 rad/s^2, and by the Ruckig blend.
robot: ur5
planners:
  - {id: traj.toppra, options: {gridpoints: 200}}
  - {id: traj.ruckig_blend}
time_limit: 5
seed: 0
time_parameterization:
  cartesian:
    start: [0.3, -1.4, 1.6, -1.8, -1.57, 0.2]
    line_to: {position: [0.40, 0.15, 0.40], rpy: [-3.113, 0.0066, -1.0]}
    poses: 40
  limits: {velocity: 1.0, acceleration: 2.0}
  check_collisions: false
expected:
  status: solved
  figures:
    violations: {value: 0, abs_tol: 0}
