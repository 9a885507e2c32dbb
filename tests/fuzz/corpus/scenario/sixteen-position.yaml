# A published 16-position dual-axis rotation scheme on the paper's system: the same site, sensor
# errors, noise and filter as config/zhang2015.yaml, but the IMU is indexed between discrete
# positions by 180-degree turns of the inner (Z) and outer (X) gimbals with a dwell at each
# position, instead of the paper's continuous bi-directional Z rotation.
#
# Source: the 16-position ("16-sequence") scheme of Yuan, Liao and Han, "Error compensation of an
# optical gyro INS by multi-axis rotation", Meas. Sci. Technol. 23 (2012) 025102, the usual
# 16-position reference of the later literature that compares 16-, 32- and 64-position schemes
# (e.g. Chen et al., Sensors 26 (2026) 1796). It is four 4-position sequences whose order (Z-X
# or X-Z) and directions alternate, so that the errors left by one sequence (scale factor and
# misalignment errors coupled with the turns) are cancelled by the next:
#   turn:   1   2   3   4 |  5   6   7   8 |  9  10  11  12 | 13  14  15  16
#   axis:   Z   X   Z   X |  X   Z   X   Z |  Z   X   Z   X |  X   Z   X   Z
#   angle: +180 +180 -180 -180 | +180 +180 -180 -180 | -180 -180 +180 +180 | -180 -180 +180 +180
# Position after each turn as (theta_z, theta_x), deg:
#   (180,0) (180,180) (0,180) (0,0) | (0,180) (180,180) (180,0) (0,0) |
#   (-180,0) (-180,-180) (0,-180) (0,0) | (0,-180) (-180,-180) (-180,0) (0,0)
# i.e. four distinct attitudes (Z up/down x two headings), each visited four times per cycle.
# The sequence is written from the published descriptions of the scheme; the paper's own figure
# was not at hand to check it against. Rates, accelerations and dwell are this file's choice (the paper's are not used):
# 10 deg/s, 10 deg/s^2, 60 s dwell, i.e. 16 x 79 s = 1264 s per cycle, close to the 1254 s of
# the paper's cycle, so that 1 h runs of both schemes can be compared.
# Every key is documented with its unit and default in config/README.md.
name: sixteen-position
description: >-
  Paper's dual-axis RINS (gyros 0.03 deg/h, accelerometers 50 ug) on a stationary base under the
  16-position dual-axis scheme of Yuan et al. 2012 (180 deg turns about Z and X, 60 s dwell);
  same residual installation errors, lever arms, noise and filter as zhang2015.

run:
  rate_hz: 20
  duration_s: 3600
  seed: 1

site:                       # Beihang University, Beijing
  latitude_deg: 39.98
  longitude_deg: 116.34
  height_m: 50
  heading_deg: 0
  pitch_deg: 0
  roll_deg: 0

rotation:
  name: sixteen-position (Yuan et al. 2012)
  start_dwell_s: 10
  repeat: 0                 # until the end of the run
  segments:
    # sequence 1: Z-X, forward then back
    - {axis: z, angle_deg: 180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: x, angle_deg: 180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: z, angle_deg: -180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: x, angle_deg: -180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    # sequence 2: X-Z
    - {axis: x, angle_deg: 180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: z, angle_deg: 180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: x, angle_deg: -180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: z, angle_deg: -180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    # sequence 3: Z-X, reversed directions
    - {axis: z, angle_deg: -180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: x, angle_deg: -180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: z, angle_deg: 180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: x, angle_deg: 180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    # sequence 4: X-Z, reversed directions
    - {axis: x, angle_deg: -180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: z, angle_deg: -180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: x, angle_deg: 180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}
    - {axis: z, angle_deg: 180, rate_deg_s: 10, accel_deg_s2: 10, dwell_s: 60}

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
  zupt_sigma_mm_s: 0.001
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
