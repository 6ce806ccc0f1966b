# Expected outcome of every file in tests/hostile (tests/test_hostile.py).
# exit 2: bad input; `field` must appear in the one-line stderr message (with the file name).
# exit 1: a documented status of every run (`status`). `needs`: a feature of another branch;
# the case is skipped while the planner's options accept the value.
arm_goal_pose_max_solutions_string.yaml:
  class: numbers
  exit: 2
  field: arm_plan.goal_pose.max_solutions
  kind: arm_plan
arm_goal_string.yaml:
  class: numbers
  exit: 2
  field: arm_plan.goal[0]
  kind: arm_plan
arm_moveit_request_start_outside_limits.yaml:
  class: semantics
  exit: 2
  field: start_state.panda_joint4
  kind: arm_plan
arm_moveit_scene_without_world.yaml:
  class: semantics
  exit: 2
  field: world
  kind: arm_plan
arm_option_batch_string.yaml:
  class: numbers
  exit: 2
  field: planners[0].options.search.batch
  kind: arm_plan
arm_option_edge_resolution_zero.yaml:
  class: options
  exit: 2
  field: planners[0].options.checker.edge_resolution_m
  kind: arm_plan
arm_option_inflate_negative.yaml:
  class: options
  exit: 2
  field: planners[0].options.checker.inflate_m
  kind: arm_plan
arm_option_nan.yaml:
  class: nan_inf
  exit: 2
  field: planners[0].options.search.improve_time_s
  kind: arm_plan
arm_option_range_negative.yaml:
  class: options
  exit: 2
  field: planners[0].options.search.range
  kind: arm_plan
arm_option_range_zero.yaml:
  class: options
  exit: 2
  field: planners[0].options.search.range
  kind: arm_plan
arm_start_outside_limits.yaml:
  class: semantics
  exit: 2
  field: arm_plan.start[1]
  kind: arm_plan
cspace_connectivity_26_in_2d.yaml:
  class: options
  exit: 2
  field: planners[0].options.connectivity
  kind: cspace
cspace_connectivity_5.yaml:
  class: options
  exit: 2
  field: planners[0].options.connectivity
  kind: cspace
cspace_goal_nan.yaml:
  class: nan_inf
  exit: 2
  field: cspace.goal[1]
  kind: cspace
cspace_joint_index_out_of_range.yaml:
  class: semantics
  exit: 2
  field: cspace.joints[1]
  kind: cspace
cspace_joints_bool.yaml:
  class: numbers
  exit: 2
  field: cspace.joints[0]
  kind: cspace
cspace_map_past_time_limit.yaml:
  class: limits
  exit: 1
  kind: cspace
  status: timeout
cspace_resolution_20000.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.resolution
  kind: cspace
cspace_resolution_string.yaml:
  class: numbers
  exit: 2
  field: planners[0].options.resolution
  kind: cspace
cspace_resolution_zero.yaml:
  class: options
  exit: 2
  field: planners[0].options.resolution
  kind: cspace
cspace_spot_checks_negative.yaml:
  class: options
  exit: 2
  field: planners[0].options.spot_checks
  kind: cspace
cspace_start_outside_limits.yaml:
  class: semantics
  exit: 2
  field: cspace.start[0]
  kind: cspace
cspace_start_string.yaml:
  class: numbers
  exit: 2
  field: cspace.start[0]
  kind: cspace
ik_analytic_option_bool_as_string.yaml:
  class: numbers
  exit: 2
  field: planners[0].options.within_limits
  kind: ik
ik_current_bool.yaml:
  class: numbers
  exit: 2
  field: ik.current[0]
  kind: ik
ik_current_outside_limits.yaml:
  class: semantics
  exit: 2
  field: ik.current[0]
  kind: ik
ik_deeply_nested_description.yaml:
  class: yaml
  exit: 2
  field: description
  kind: ik
ik_description_alias_bomb.yaml:
  class: yaml
  exit: 2
  field: aliases
  kind: ik
ik_duplicate_key.yaml:
  class: yaml
  exit: 2
  field: duplicate key
  kind: ik
ik_format_version_bool.yaml:
  class: numbers
  exit: 2
  field: format_version
  kind: ik
ik_line_steps_float.yaml:
  class: numbers
  exit: 2
  field: ik.line.steps
  kind: ik
ik_line_steps_huge.yaml:
  class: sizes
  exit: 2
  field: ik.line.steps
  kind: ik
ik_nlp_margin_nan.yaml:
  class: nan_inf
  exit: 2
  field: planners[0].options.margin
  kind: ik
ik_numeric_damping_negative.yaml:
  class: options
  exit: 2
  field: planners[0].options.damping
  kind: ik
ik_numeric_iterations_string.yaml:
  class: numbers
  exit: 2
  field: planners[0].options.max_iterations
  kind: ik
ik_numeric_restarts_float.yaml:
  class: numbers
  exit: 2
  field: planners[0].options.max_restarts
  kind: ik
ik_numeric_solutions_zero.yaml:
  class: options
  exit: 2
  field: planners[0].options.num_solutions
  kind: ik
ik_obstacle_radius_string.yaml:
  class: numbers
  exit: 2
  field: scene.obstacles[0].radius
  kind: ik
ik_position_tolerance_nan.yaml:
  class: nan_inf
  exit: 2
  field: ik.position_tolerance
  kind: ik
ik_python_tag.yaml:
  class: yaml
  exit: 2
  field: line 10
  kind: ik
ik_recursive_alias.yaml:
  class: yaml
  exit: 2
  field: aliases
  kind: ik
ik_robot_param_bool.yaml:
  class: numbers
  exit: 2
  field: robot.params.l2
  kind: ik
ik_robot_param_nan.yaml:
  class: nan_inf
  exit: 2
  field: robot.params.l2
  kind: ik
ik_robot_param_string.yaml:
  class: numbers
  exit: 2
  field: robot.params.l1
  kind: ik
ik_seed_bool.yaml:
  class: numbers
  exit: 2
  field: seed
  kind: ik
ik_target_position_string.yaml:
  class: numbers
  exit: 2
  field: ik.target.position[0]
  kind: ik
ik_time_limit_inf.yaml:
  class: nan_inf
  exit: 2
  field: time_limit
  kind: ik
ik_time_limit_string.yaml:
  class: numbers
  exit: 2
  field: time_limit
  kind: ik
ik_time_limit_zero.yaml:
  class: limits
  exit: 2
  field: time_limit
  kind: ik
ik_weights_inf.yaml:
  class: nan_inf
  exit: 2
  field: ik.weights[0]
  kind: ik
mobile_base_param_string.yaml:
  class: numbers
  exit: 2
  field: mobile_plan.base.params.half_axle
  kind: mobile_plan
mobile_bounds_nan.yaml:
  class: nan_inf
  exit: 2
  field: mobile_plan.world.bounds[2]
  kind: mobile_plan
mobile_bug_hits_string.yaml:
  class: numbers
  exit: 2
  field: planners[0].options.max_hits
  kind: mobile_plan
mobile_casadi_smooth_self.yaml:
  class: options
  exit: 2
  field: planners[0].options.base_planner
  kind: mobile_plan
mobile_casadi_smooth_unknown_base.yaml:
  class: options
  exit: 2
  field: planners[0].options.base_planner
  kind: mobile_plan
mobile_clearance_negative.yaml:
  class: limits
  exit: 2
  field: mobile_plan.clearance_margin
  kind: mobile_plan
mobile_control_vmax_nan.yaml:
  class: nan_inf
  exit: 2
  field: planners[0].options.v_max
  kind: mobile_plan
mobile_disc_radius_zero.yaml:
  class: limits
  exit: 2
  field: mobile_plan.world.obstacles[2].disc.radius
  kind: mobile_plan
mobile_grid_cells_1mm.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.cell
  kind: mobile_plan
mobile_grid_row_number.yaml:
  class: numbers
  exit: 2
  field: mobile_plan.world.grid.rows[1]
  kind: mobile_plan
mobile_ompl_resolution_zero.yaml:
  class: options
  exit: 2
  field: planners[0].options.resolution
  kind: mobile_plan
mobile_ompl_step_tiny.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.step_m
  kind: mobile_plan
mobile_potential_endless_escapes.yaml:
  class: limits
  exit: 1
  kind: mobile_plan
  status: timeout
mobile_potential_resolution_1mm.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.resolution
  kind: mobile_plan
mobile_quadtree_past_time_limit.yaml:
  class: limits
  exit: 1
  kind: mobile_plan
  status: timeout
mobile_quadtree_tiny_min_cell.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.min_cell
  kind: mobile_plan
mobile_start_bool.yaml:
  class: numbers
  exit: 2
  field: mobile_plan.start[0]
  kind: mobile_plan
mobile_turning_radius_inf.yaml:
  class: nan_inf
  exit: 2
  field: mobile_plan.turning_radius
  kind: mobile_plan
mobile_vertex_string.yaml:
  class: numbers
  exit: 2
  field: mobile_plan.world.obstacles[0].polygon[1][0]
  kind: mobile_plan
mobile_vfh_1e8_beams.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.n_beams
  kind: mobile_plan
mobile_vfh_1e8_sectors.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.n_sectors
  kind: mobile_plan
mobile_vfh_smoothing_wider_than_sectors.yaml:
  class: options
  exit: 2
  field: planners[0].options.smoothing
  kind: mobile_plan
mobile_voronoi_spacing_tiny.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.spacing
  kind: mobile_plan
mobile_wavefront_connectivity_5.yaml:
  class: options
  exit: 2
  field: planners[0].options.connectivity
  kind: mobile_plan
mobile_wavefront_resolution_1um.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.resolution
  kind: mobile_plan
mobile_wavefront_resolution_zero.yaml:
  class: options
  exit: 2
  field: planners[0].options.resolution
  kind: mobile_plan
mobile_yaw_string.yaml:
  class: numbers
  exit: 2
  field: mobile_plan.world.obstacles[1].box.yaw
  kind: mobile_plan
traj_blend_sweeps_huge.yaml:
  class: limits
  exit: 2
  field: planners[0].options.max_sweeps
  kind: trajectory
traj_cubic_scaling_unknown.yaml:
  class: options
  exit: 2
  field: planners[0].options.time_scaling
  kind: trajectory
traj_lspb_fraction_above_one.yaml:
  class: options
  exit: 2
  field: planners[0].options.acceleration_fraction
  kind: trajectory
traj_ruckig_time_limit_negative.yaml:
  class: limits
  exit: 2
  field: time_limit
  kind: trajectory
traj_sample_period_tiny.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.sample_period
  kind: trajectory
traj_sample_period_zero.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.sample_period
  kind: trajectory
traj_times_decreasing.yaml:
  class: semantics
  exit: 2
  field: trajectory.times
  kind: trajectory
traj_times_inf.yaml:
  class: nan_inf
  exit: 2
  field: trajectory.times[2]
  kind: trajectory
traj_toppra_gridpoints_huge.yaml:
  class: sizes
  exit: 2
  field: planners[0].options.gridpoints
  kind: trajectory
traj_toppra_gridpoints_string.yaml:
  class: numbers
  exit: 2
  field: planners[0].options.gridpoints
  kind: trajectory
traj_units_unknown.yaml:
  class: options
  exit: 2
  field: trajectory.units
  kind: trajectory
traj_velocity_bool.yaml:
  class: numbers
  exit: 2
  field: trajectory.limits.velocity
  kind: trajectory
traj_velocity_tiny.yaml:
  class: sizes
  exit: 1
  kind: trajectory
  status: failed
traj_velocity_zero.yaml:
  class: limits
  exit: 2
  field: trajectory.limits.velocity
  kind: trajectory
traj_verify_hz_inf.yaml:
  class: nan_inf
  exit: 2
  field: planners[0].options.verify_hz
  kind: trajectory
traj_waypoint_nan.yaml:
  class: nan_inf
  exit: 2
  field: trajectory.waypoints[1][1]
  kind: trajectory
traj_waypoint_outside_limits.yaml:
  class: semantics
  exit: 2
  field: trajectory.waypoints[
  kind: trajectory
traj_waypoint_string.yaml:
  class: numbers
  exit: 2
  field: trajectory.waypoints[1][1]
  kind: trajectory
