#!/usr/bin/env bash
# check_calibrate.sh RINS DIR: `rins calibrate --duration-s 120 --out DIR` on the default
# scenario exits 0, prints the side-by-side table (online | smoothed | paper fit) with every row and the statistics, and writes states.csv
# (every state, 10 Hz), calibration.yaml, smoothed_calibration.yaml, nav_prior.csv, nav_final.csv, scenario.resolved.yaml
# and no IMU log.
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
rm -rf "$dir"

output=$("$rins" calibrate --duration-s 120 --out "$dir" 2>&1)
code=$?
printf '%s\n' "$output"
[[ $code -eq 0 ]] || fail "exit code $code, expected 0"

has() { grep -Eq -- "$1" <<<"$output" || fail "output does not match /$1/"; }
num='-?[0-9]+\.[0-9]+'
has "^parameter +truth +online +±3σ +smoothed +±3σ +paper fit +±3σ +unit$"
for row in dbeta_ax:arcsec dbeta_ay:arcsec lever_y_y:mm lever_y_z:mm lever_z_y:mm lever_z_z:mm R_ay:mm theta_ay:deg \
  R_az:mm theta_az:deg gyro_drift_x:deg/h gyro_drift_y:deg/h gyro_drift_z:deg/h accel_bias_x:ug accel_bias_y:ug \
  accel_bias_z:ug; do
  has "^${row%%:*} +$num +$num +$num +$num +$num +(($num +$num)|-) +${row#*:}( +(weak|UNOBSERVABLE) \(σ/σ₀ $num\))?$"
done
# what 120 s cannot inform is marked (σ/σ₀ against rins observability's thresholds)
has "^gyro_drift_z .* deg/h +UNOBSERVABLE \(σ/σ₀ $num\)$"
has "^online: the filter at the end; smoothed: the iterated fixed-point smoother"
has "^  smoothed     .*smoothed_calibration\.yaml  \([0-9]+ iterations, $num s\)$"
[[ -s $dir/smoothed_calibration.yaml ]] || fail "no smoothed_calibration.yaml"
grep -Eq '^prior:' "$dir/smoothed_calibration.yaml" || fail "smoothed_calibration.yaml is not a prior: section"
has "^filter: 2400 samples \(120\.000 s\), ZUPTs [0-9]+ accepted / [0-9]+ rejected by the gate / [0-9]+ skipped at ramp kinks, 0 covariance health failures; filter pass \(the simulation, the filter and states\.csv; beside it on a second thread: the navigation with the prior \(nav_prior\.csv\), the paper fit's accumulation\): $num s wall time, [0-9]+ samples/s$"
has "^navigation with the prior calibration: max horizontal velocity error $num mm/s"
has "^navigation with the final calibration: max horizontal velocity error $num mm/s"
has "truth: the simulation"

# states.csv: t, then per state of the layout; a row every 0.1 s from 0 to 120 s
states=$dir/states.csv
header=$(head -1 "$states")
[[ $header == t,phi_e,phi_e_sigma,phi_n,* ]] || fail "states.csv header: $header"
[[ $header == *,dbeta_ax,dbeta_ax_sigma,dbeta_ax_true,* ]] || fail "states.csv header lacks dbeta_ax: $header"
[[ $header == *,lever_z_z,lever_z_z_sigma,lever_z_z_true ]] || fail "states.csv header ends wrong: $header"
columns=$(awk -F, 'NR == 1 { print NF }' "$states")
[[ $columns -eq 55 ]] || fail "states.csv has $columns columns, expected 55"
rows=$(($(wc -l <"$states") - 1))
[[ $rows -eq 1201 ]] || fail "states.csv has $rows rows, expected 1201 (10 Hz over 120 s)"
awk -F, -v n=55 'NR > 1 && NF != n { exit 1 } NR > 2 && ($1 - prev < 0.0999 || $1 - prev > 0.1001) { exit 1 } { prev = $1 }' \
  "$states" || fail "states.csv rows are not every 0.1 s with 55 fields"
[[ $(tail -1 "$states" | cut -d, -f1) == 120 ]] || fail "states.csv does not end at t = 120"

# calibration.yaml: a prior section in the scenario's units
cal=$dir/calibration.yaml
for key in '^prior:' '^  gyro:' 'bias_deg_per_h: \[' '^  accel:' 'bias_ug: \[' 'installation_arcsec: \{beta_ax: ' \
  'lever_arm_mm:' '^      y: \['; do
  grep -Eq -- "$key" "$cal" || fail "calibration.yaml lacks /$key/"
done
if python3 -c 'import yaml' 2>/dev/null; then
  python3 -c 'import sys, yaml; d = yaml.safe_load(open(sys.argv[1])); assert set(d) == {"prior"}; assert len(d["prior"]["accel"]["lever_arm_mm"]["z"]) == 3' "$cal" ||
    fail "calibration.yaml is not the expected YAML"
fi

# the navigation re-runs: nav format with the error columns, every sample
for nav in nav_prior nav_final; do
  [[ $(head -1 "$dir/$nav.csv") == t,q_w,q_x,q_y,q_z,v_e,v_n,v_u,lat_deg,lon_deg,h_m,phi_e_arcsec,phi_n_arcsec,phi_u_arcsec,dv_e,dv_n,dv_u,dp_e,dp_n,dp_u ]] ||
    fail "$nav.csv header"
  [[ $(wc -l <"$dir/$nav.csv") -eq 2402 ]] || fail "$nav.csv rows"
done
grep -Eq "duration_s: 120" "$dir/scenario.resolved.yaml" || fail "scenario.resolved.yaml lacks the duration"
[[ ! -e $dir/imu.csv ]] || fail "imu.csv written without --save-log"
echo "check_calibrate: ok"
