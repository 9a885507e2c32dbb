# The paper's experiment (Zhang et al. 2015, Sensors 15, doi:10.3390/s150818443), in simulation:
# a dual-axis RINS standing still on a marble platform, 1 h at 20 Hz, Z turned bi-directionally
# ten times at 6°/s, then 180° about X at 30°/s, and again with Z down, and so on.
# Every key is documented with its unit and default in config/README.md.
name: zhang2015
description: >-
  Paper's dual-axis RINS (gyros 0.03 deg/h, accelerometers 50 ug) on a stationary base, paper's
  rotation scheme, residual installation errors dbeta_ax = -5.5 arcsec, dbeta_ay = +12.3 arcsec and
  lever arms of the y and z accelerometers about X of 1-3 cm; navigation-grade noise.

run:
  rate_hz: 20
  duration_s: 3600
  seed: 1

site:                       # Beihang University, Beijing
  latitude_deg: 39.98
  longitude_deg: 116.34
  height_m: 50
  heading_deg: 0            # base aligned with the navigation frame, as in the paper (§2.1.1)
  pitch_deg: 0
  roll_deg: 0

rotation:
  name: zhang2015
  start_dwell_s: 10
  repeat: 0                 # until the end of the run
  segments:
    # Z up: ten alternating full turns about the IMU z axis
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0, times: 9, alternate: true}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 5}
    # flip about the outer (body x) axis: Z now points down
    - {axis: x, angle_deg: 180, rate_deg_s: 30, accel_deg_s2: 30, dwell_s: 5}
    # Z down: the same ten turns
    - {axis: z, angle_deg: 360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 0, times: 9, alternate: true}
    - {axis: z, angle_deg: -360, rate_deg_s: 6, accel_deg_s2: 6, dwell_s: 5}
    # flip back: Z up again
    - {axis: x, angle_deg: -180, rate_deg_s: 30, accel_deg_s2: 30, dwell_s: 5}

truth:
  gyro:
    bias_deg_per_h: [0.03, -0.03, 0.03]
  accel:
    bias_ug: [50, -50, 50]
    installation_arcsec: {beta_ax: 14.5, beta_ay: -27.7, alpha_ax: 8.0, alpha_ay: -6.0, delta_azx: 5.0, delta_azy: -4.0}
    lever_arm_mm:           # accelerometer positions in s relative to the rotation centre O
      x: [0, 0, 0]
      y: [0, 15, -10]       # R_ay = 18.0 mm
      z: [0, -12, 22]       # R_az = 25.1 mm

prior:                      # "calibrated beforehand" (multi-position calibration): what navigation compensates with
  gyro:
    bias_deg_per_h: [0, 0, 0]
  accel:
    bias_ug: [0, 0, 0]
    installation_arcsec: {beta_ax: 20.0, beta_ay: -40.0, alpha_ax: 8.0, alpha_ay: -6.0, delta_azx: 5.0, delta_azy: -4.0}
    lever_arm_mm: {x: [0, 0, 0], y: [0, 0, 0], z: [0, 0, 0]}

noise:                      # a navigation-grade IMU
  gyro_arw_deg_per_sqrt_h: 0.002
  gyro_bias_instability_deg_per_h: 0.003
  gyro_bias_corr_time_s: 3600
  accel_vrw_ug_per_sqrt_hz: 8
  accel_bias_instability_ug: 2
  accel_bias_corr_time_s: 3600
  encoder_resolution_arcsec: 0

nav:
  vertical_channel: reference_height   # reference_height | free
  vertical_loop_period_s: 100
  initial:
    attitude_error_arcsec: [5, -4, 30]

filter:                     # the online calibration filter, tuned to the noise above
  propagation_rate_hz: 10
  zupt_rate_hz: 10
  zupt_sigma_mm_s: 0.001     # the base is still: the ZUPT itself is exact; VRW between ZUPTs is 0.025 mm/s
  gate_chi2: 16.27          # 99.9 % of chi-square with 3 degrees of freedom
  noise:
    gyro_arw_deg_per_sqrt_h: 0.002
    accel_vrw_ug_per_sqrt_hz: 8
    gyro_bias_rw_deg_per_h_per_sqrt_h: 0.00424    # sqrt(2 sigma^2 / tau) of the bias instability
    accel_bias_rw_ug_per_sqrt_s: 0.0471
  initial_sigma:
    attitude_arcsec: [10, 10, 60]
    velocity_m_s: [0.001, 0.001, 0.001]
    position_m: [0.1, 0.1, 0.1]
    gyro_bias_deg_per_h: [0.05, 0.05, 0.05]
    accel_bias_ug: [100, 100, 100]
    dbeta_arcsec: 30
    lever_arm_mm: 30
