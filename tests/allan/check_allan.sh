#!/usr/bin/env bash
# check_allan.sh RINS DIR: `rins allan` on the default scenario simulated without rotation
# (600 s) exits 0, prints both tables with the truth, no bump, and writes allan.csv,
# allan_fit.csv, allan_bumps.csv and the resolved, static scenario; on a static log it runs
# without a truth; on a log of a ring-laser-gyro IMU (make_rlg_log.py: quantized, a residual
# 2 Hz dither on gyro_x) it reports the quantization, no floor, rate random walk or ramp, and
# the hump of gyro_x only; it refuses a log whose gimbals turn and bad options with exit 2.
set -uo pipefail
rins=$1
dir=$2
rm -rf "$dir"
fail() {
  echo "check_allan: $*" >&2
  exit 1
}
# run CODE ARGS...: run `rins ARGS...`, expect exit CODE; the combined output is in $output
run() {
  local code=$1
  shift
  output=$("$rins" "$@" 2>&1)
  local got=$?
  printf '%s\n' "$output"
  [[ $got -eq $code ]] || fail "rins $*: exit code $got, expected $code"
}
has() { grep -Eq -- "$1" <<<"$output" || fail "output does not match /$1/"; }
num='[0-9.e+-]+'

run 0 allan --duration-s 600 --out "$dir/sim"
has "^allan: 12000 samples, τ0 = 0\.05 s \(600 s\); overlapping Allan deviation at 13 τ from 0\.05 to 204\.8 s$"
has "^gyros +Q arcsec +ARW deg/√h +B deg/h +RRW deg/h/√h +R deg/h/h +B min deg/h +GM σ deg/h +GM T s$"
has "^accelerometers +Q µg·s +VRW µg/√Hz +B µg +RRW µg/√s +R µg/s +B min µg +GM σ µg +GM T s$"
# white noise dominates 600 s of the default noise: N supported, no quantization, no ramp
for s in gyro_x gyro_y gyro_z accel_x accel_y accel_z; do
  has "^$s +estimate +unsupported +$num( +($num|unsupported)){2} +unsupported( +($num|-)){3}$"
done
has "^ +truth +0 +0\.002 +($num|unsupported) +0 +0 +$num +0\.003 +3600$"
has "^ +truth +0 +8 +($num|unsupported) +0 +0 +$num +2 +3600$"
has "^bumps \(τ ranges above the fit beyond their confidence, left out of it: dither, vibration\):$"
has "^  none$"
fit=$dir/sim/allan_fit.csv
[[ $(head -1 "$fit") == "sensor,unit,quantization_Q,white_N,bias_instability_B,rate_random_walk_K,rate_ramp_R,supported,lr_Q,lr_N,lr_B,lr_K,lr_R,lr_threshold,bumps,true_N,true_K,true_gm_sigma,true_gm_time_s" ]] ||
  fail "allan_fit.csv header: $(head -1 "$fit")"
[[ $(sed -n 2p "$fit") =~ ^gyro_x,deg/h,,$num,($num)?,($num)?,,N( [BK])*,($num,){6}0,0\.12,0,0\.003,3600$ ]] ||
  fail "allan_fit.csv gyro_x: $(sed -n 2p "$fit")"
[[ $(cat "$dir/sim/allan_bumps.csv") == "sensor,tau_first_s,tau_last_s,tau_peak_s,excess,excess_db" ]] ||
  fail "allan_bumps.csv of the simulation is not empty: $(cat "$dir/sim/allan_bumps.csv")"
csv=$dir/sim/allan.csv
header=$(head -1 "$csv")
[[ $header == "tau_s,gyro_x_deg_h,gyro_y_deg_h,gyro_z_deg_h,accel_x_ug,accel_y_ug,accel_z_ug,count,edf" ]] ||
  fail "allan.csv header: $header"
rows=$(($(wc -l <"$csv") - 1))
[[ $rows -eq 13 ]] || fail "allan.csv has $rows rows, expected 13 (m = 1, 2, ..., 4096)"
[[ $(sed -n 2p "$csv") == 0.05,*,11999,* ]] || fail "allan.csv first row: $(sed -n 2p "$csv")"
grep -Eq "^    \[\]$" "$dir/sim/scenario.resolved.yaml" || fail "the resolved scenario is not static"

# a static log (simulated from the resolved, static scenario): no truth, no resolved scenario
run 0 simulate --config "$dir/sim/scenario.resolved.yaml" --duration-s 60 --out "$dir/static"
run 0 allan --log "$dir/static/imu.csv" --out "$dir/log" --taus 4
has "^allan: 1200 samples, τ0 = 0\.05 s \(60 s\)"
grep -q truth <<<"$output" && fail "a log has no truth rows"
[[ -e $dir/log/scenario.resolved.yaml ]] && fail "no scenario for a log"
[[ -f $dir/log/allan.csv ]] || fail "no allan.csv for the log"

# a ring-laser-gyro IMU, 300 s at 100 Hz: quantization and white noise on every sensor; the
# residual 2 Hz dither of gyro_x a bump around τ = 0.186 s, on no other sensor
python3 tests/allan/make_rlg_log.py "$dir/rlg.csv" 300 || fail "make_rlg_log.py failed"
run 0 allan --log "$dir/rlg.csv" --out "$dir/rlg"
for s in gyro_x gyro_y gyro_z accel_x accel_y accel_z; do
  has "^$s +estimate +$num +$num +unsupported +unsupported +unsupported( +($num|-)){3}$"
done
has "^  gyro_x +τ ($num) … ($num) s: peak ×$num \($num dB\) at $num s$"
grep -Eq "^  (gyro_[yz]|accel_.) +τ" <<<"$output" && fail "a bump on a sensor without one"
[[ $(tail -n +2 "$dir/rlg/allan_bumps.csv" | cut -d, -f1 | sort -u) == gyro_x ]] ||
  fail "allan_bumps.csv: $(cat "$dir/rlg/allan_bumps.csv")"
IFS=, read -r _ first last peak _ <<<"$(sed -n 2p "$dir/rlg/allan_bumps.csv")"
awk -v a="$first" -v b="$last" 'BEGIN { exit !(a <= 0.186 && b >= 0.186) }' ||
  fail "the bump τ $first … $last s does not hold the dither's peak at 0.186 s"
python3 tests/allan/make_rlg_log.py "$dir/rlg_clean.csv" 300 --no-dither-residual || fail "make_rlg_log.py failed"
run 0 allan --log "$dir/rlg_clean.csv" --out "$dir/rlg_clean"
has "^  none$"

# the default scenario turns the gimbals after 10 s: refused, naming the file and the line
run 0 simulate --duration-s 30 --out "$dir/turning"
run 2 allan --log "$dir/turning/imu.csv" --out "$dir/turning_allan"
has "^rins: error: .*turning/imu\.csv:[0-9]+: enc_z moved $num deg from the first row \(tolerance 0\.01 deg\): allan needs a static IMU"
run 2 allan --duration-s 60 --taus -1 --out "$dir/bad"
has "^rins: error: --taus: Value -1 not in range 0 to 1000"
run 2 allan --log "$dir/static/imu.csv" --seed 3 --out "$dir/bad"
has "^rins: error: --seed excludes --log"
run 2 allan --log "$dir/no_such.csv" --out "$dir/bad"
has "^rins: error: .*no_such\.csv: cannot open"
echo "check_allan: ok"
