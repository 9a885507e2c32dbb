# Resolved configuration of scenario 'zhang2015': every key, defaults filled in, in the units of the key names.
# Rotation segments are expanded (one entry per turn; times/alternate applied).
# Loaded from: config/zhang2015.yaml

name: zhang2015
description: Paper's dual-axis RINS (gyros 0.03 deg/h, accelerometers 50 ug) on a stationary base, paper's rotation scheme, residual installation errors dbeta_ax = -5.5 arcsec, dbeta_ay = +12.3 arcsec and lever arms of the y and z accelerometers about X of 1-3 cm; navigation-grade noise.
run:
  rate_hz: 20
  duration_s: 2
  seed: 1
site:
  latitude_deg: 39.98
  longitude_deg: 116.34
  height_m: 50
  heading_deg: 0
  pitch_deg: 0
  roll_deg: 0
rotation:
  name: zhang2015
  start_dwell_s: 10
  repeat: 0
  segments:
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 5}
    - {axis: x, angle_deg: 180, rate_deg_s: 30, accel_deg_s2: 30, dwell_s: 5}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 5}
    - {axis: x, angle_deg: -180, rate_deg_s: 30, accel_deg_s2: 30, dwell_s: 5}
truth:
  gyro:
    bias_deg_per_h: [0.03, -0.03, 0.03]
    scale_misalignment_ppm:
      - [0, 0, 0]
      - [0, 0, 0]
      - [0, 0, 0]
  accel:
    bias_ug: [50, -50, 50]
    installation_arcsec: {beta_ax: 14.5, beta_ay: -27.7, alpha_ax: 8, alpha_ay: -6, delta_azx: 5, delta_azy: -4}
    lever_arm_mm:
      x: [0, 0, 0]
      y: [0, 15, -10]
      z: [0, -12, 22]
prior:
  gyro:
    bias_deg_per_h: [0, 0, 0]
    scale_misalignment_ppm:
      - [0, 0, 0]
      - [0, 0, 0]
      - [0, 0, 0]
  accel:
    bias_ug: [0, 0, 0]
    installation_arcsec: {beta_ax: 20, beta_ay: -40, alpha_ax: 8, alpha_ay: -6, delta_azx: 5, delta_azy: -4}
    lever_arm_mm:
      x: [0, 0, 0]
      y: [0, 0, 0]
      z: [0, 0, 0]
noise:
  gyro_arw_deg_per_sqrt_h: 0.002
  gyro_bias_instability_deg_per_h: 0.003
  gyro_bias_corr_time_s: 3600
  gyro_rate_random_walk_deg_per_h_per_sqrt_h: 0
  accel_vrw_ug_per_sqrt_hz: 8
  accel_bias_instability_ug: 2
  accel_bias_corr_time_s: 3600
  accel_random_walk_ug_per_sqrt_s: 0
  encoder_resolution_arcsec: 0
bump:
  start_s: 0
  duration_s: 0
  ramp_s: 0.5
  speed_m_s: 0
  direction_enu: [1, 0, 0]
nav:
  vertical_channel: reference_height
  vertical_loop_period_s: 100
  initial:
    attitude_error_arcsec: [5, -4, 30]
    velocity_error_m_s: [0, 0, 0]
    position_error_m: [0, 0, 0]
filter:
  propagation_rate_hz: 10
  zupt_rate_hz: 10
  zupt_sigma_mm_s: 0.001
  gate_chi2: 16.27
  zupt_skip_accel_jump_deg_s2: 1
  known_position: false
  position_sigma_m: 0.01
  feedback: true
  noise:
    gyro_arw_deg_per_sqrt_h: 0.002
    accel_vrw_ug_per_sqrt_hz: 8
    gyro_bias_rw_deg_per_h_per_sqrt_h: 0.00424
    accel_bias_rw_ug_per_sqrt_s: 0.0471
    dbeta_rw_arcsec_per_sqrt_h: 0
    lever_arm_rw_mm_per_sqrt_h: 0
    position_rw_mm_per_sqrt_s: 1
  initial_sigma:
    attitude_arcsec: [10, 10, 60]
    velocity_m_s: [0.001, 0.001, 0.001]
    position_m: [0.1, 0.1, 0.1]
    gyro_bias_deg_per_h: [0.05, 0.05, 0.05]
    accel_bias_ug: [100, 100, 100]
    dbeta_arcsec: 30
    lever_arm_mm: 30
