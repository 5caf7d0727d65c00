# Every parameter of the simulated ground unit, wing, wind, sensors, estimator and controllers
# at its default value (the paper's tables where it gives one). SI units and radians;
# docs/parameters.md lists unit, range and source of each. Copy this file and keep only what you
# change: missing keys keep their defaults, unknown keys are refused.
wing:
  area: 9.0
  span: 2.7
  mass: 2.45
  base_pitch: -0.008726646259971648
  parasitic_drag: 0.04
  aero_alpha: [-0.14835298641951802, 0.0, 0.10471975511965978, 0.17453292519943295, 0.24434609527920614,
    0.2792526803190927, 0.3141592653589793, 0.3490658503988659]
  aero_cl: [-0.118, 0.266, 0.522, 0.67, 0.792, 0.842, 0.867, 0.826]
  aero_cd: [0.01, 0.013, 0.048, 0.083, 0.128, 0.154, 0.181, 0.218]
tether: {n_lines: 3, diameter: 0.003, density: 970.0, drag_coefficient: 1.2, inertia_mass_fraction: 0.3333333333333333,
  gravity_mass_fraction: 0.5}
environment: {air_density: 1.2, gravity: 9.81}
actuator: {omega_cl: 78.0, zeta_cl: 0.7, k_delta: 1.0, delta_max: 1.0, delta_rate_max: 3.0}
main_drum: {radius: 0.16, inertia: 0.2, torque_max: 480.0, power_max: 10000.0, friction: 0.0}
steering_drums: {radius: 0.1, power_max: 5000.0, torque_max: 100.0, tension_fraction: 0.0}
wind:
  speed: 5.0
  direction: 0.0
  reference_height: 5.0
  shear_exponent: 0.0
  min_height: 0.5
  veer: 0.0
  turbulence_intensity: 0.0
  turbulence_time_constant: 4.0
  vertical_turbulence_ratio: 0.5
  gusts: []
  direction_changes: []
sensors:
  line_angle: {noise_std: 0.0035, bias_phi: 0.0, bias_theta: 0.0, rate_hz: 100.0}
  encoders: {length_noise_std: 0.002, speed_noise_std: 0.02, length_bias: 0.0, rate_hz: 100.0}
  load_cell: {noise_std: 5.0, bias: 0.0, rate_hz: 100.0}
  anemometer: {height: 5.0, speed_noise_std: 0.1, direction_noise_std: 0.03, speed_bias: 0.0, direction_bias: 0.0,
    rate_hz: 10.0}
sim:
  step: 0.002
  seed: 0
  min_tether_length: 2.0
  max_elevation: 1.5
  mode: lockstep
  lockstep_deadline: 1.0
  realtime_factor: 1.0
  viewer_rate: 0.0
  startup_timeout: 20.0
  startup_subscribers: 0
  startup_clock_subscribers: 0
  duration: 0.0
  command_source_timeout: 1.0
  initial: {theta: 0.5, phi: 0.0, r: 50.0, theta_dot: 0.0, phi_dot: 0.0, r_dot: 0.0, delta: 0.0}
  faults: []
estimator: {angle_jerk_psd: 2.0, angle_noise_std: 0.0035, angle_rate_init_std: 1.0, angle_accel_init_std: 1.0,
  length_jerk_psd: 5.0, length_noise_std: 0.002, speed_noise_std: 0.02, length_rate_init_std: 2.0, length_accel_init_std: 2.0,
  c_fixed: 0.0, c_scale: 1.0, c_fallback: 0.05, line_angle_timeout: 0.1, drum_timeout: 0.1, load_cell_timeout: 0.1,
  anemometer_timeout: 1.0, wind_hold: 60.0, sync_timeout_wall: 0.5, controller_wait_wall: 0.5, input_timeout_wall: 1.0,
  direction_source: auto, wind_speed_source: auto, force_time_constant: 0.5, anemometer_time_constant: 10.0,
  anemometer_height: 5.0, shear_exponent: 0.0, min_height: 0.5, air_density: 1.2, wing_area: 9.0, lift_coefficient: 0.8,
  efficiency: 3.5, gravity_mass: 3.5, traction_window: 20.0, traction_min_samples: 300, traction_min_phi_spread: 0.1,
  traction_hold: 120.0}
control:
  rate: 100.0
  theta_ref: 1.0
  traction: {gain: 0.224, launch_gain: 0.5, delta_max: 1.0, elevation_floor: 0.35, floor_raise_gain: 1.0,
    floor_lookahead: 1.0, floor_raise_decay: 0.002, max_floor_raise: 0.4, power_limit_fraction: 0.9, power_raise_rate: 0.2,
    max_power_raise: 0.5, gain_reference_force: 600.0, max_gain_scale: 2.5, gravity_compensation: none,
    target_azimuth: 0.3, target_elevation: 0.5, target_reference_length: 50.0, target_elevation_slope: 0.002}
  transition: {gain: 0.8, target_azimuth: 1.5707963267948966, target_lead: 0.3, feedback: gamma_r, reel_in_start_azimuth: 0.3,
    reel_in_full_azimuth: 1.4, done_azimuth: 1.0, done_dwell: 1.0, operating_point: equilibrium, done_margin: 0.1,
    done_elevation_error: 0.2, done_speed: 3.0, timeout: 45.0}
  retraction:
    controller: elevation
    side: left
    gain: 0.6
    velocity_angle_reference: static
    k_theta: -2.5
    gamma_min: 0.1
    gamma_max: 2.3707963267948964
    k_sf: [-1.4, -4.6]
    k_sf_convention: printed
    elevation_gains: scheduled
    scheduled_gains: [0.3, 1.5]
    integral_gain: 0.0
    integral_limit: 0.3
    feedforward: load
    velocity_angle_feedforward: load
    max_steering: 1.0
  supervisor: {max_length: 150.0, min_length: 50.0, cycles: 3, min_elevation: 0.15, recovery_margin: 0.1,
    max_elevation: 1.35, overfly_azimuth: 2.2, overfly_stop_azimuth: 2.5, safe_elevation: 1.1, estimate_timeout: 0.5,
    input_timeout_wall: 1.0}
  reeling: {traction_coefficient: 0.0, traction_torque_factor: 1.0, torque_min: 20.0, torque_max: 400.0,
    retraction_mode: speed, retraction_speed: -2.5, reel_in_schedule: wind, reel_in_margin: 0.8, max_static_azimuth: 1.9,
    min_reel_in_speed: 0.5, transition_speed: 0.0, controller_wait_wall: 0.5, overfly_release_force: 60.0,
    retraction_torque: 30.0, speed_gain: 400.0, acceleration: 1.0, torque_rate: 400.0}
