# The paper's experiment (config/zhang2015.yaml) with the full "systematic calibration" truth: all
# nine lever-arm (size-effect) components of the three accelerometers are non-zero (5–22 mm) and
# all six installation angles differ from the prior calibration (residual = truth − prior ≠ 0 for
# beta_ax, beta_ay, alpha_ax, alpha_ay, delta_azx and delta_azy). Used to test an extended error-
# state layout, and to show what the default layout (Δβ_ax, Δβ_ay and the lever arms of y and z
# about X only) leaves unmodelled. Site, rotation scheme and noise are those of zhang2015.yaml.
# Every key is documented with its unit and default in config/README.md.
name: zhang2015-full-size-effect
description: >-
  Paper's dual-axis RINS and rotation scheme with the full size effect: all nine lever-arm
  components 5-22 mm and all six installation-angle residuals non-zero (dbeta_ax = -5.5,
  dbeta_ay = +12.3, dalpha_ax = +3.0, dalpha_ay = -2.5, ddelta_azx = +2.0, ddelta_azy = -3.5
  arcsec); navigation-grade noise.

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
    # residuals (truth - prior): beta_ax -5.5, beta_ay +12.3, alpha_ax +3.0, alpha_ay -2.5,
    # delta_azx +2.0, delta_azy -3.5 arcsec
    installation_arcsec: {beta_ax: 14.5, beta_ay: -27.7, alpha_ax: 11.0, alpha_ay: -8.5, delta_azx: 7.0, delta_azy: -7.5}
    lever_arm_mm:           # accelerometer positions in s relative to the rotation centre O
      x: [8, 5, -6]         # |r_x| = 11.2 mm
      y: [-7, 15, -10]      # |r_y| = 19.3 mm; about X: R_ay = 18.0 mm
      z: [6, -12, 22]       # |r_z| = 25.8 mm; about X: R_az = 25.1 mm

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
  layout: full              # all six installation angles and seven lever-arm components (config/README.md)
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
    install_angle_arcsec: 30
    gyro_scale_ppm: 100        # used by layout full_gyro_scale only
