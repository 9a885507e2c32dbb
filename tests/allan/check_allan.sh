#!/usr/bin/env bash
# check_allan.sh RINS DIR: `rins allan` on the default scenario simulated without rotation
# (600 s) exits 0, prints both tables with the truth and writes allan.csv and the resolved,
# static scenario; on a static log it runs without a truth; it refuses a log whose gimbals turn
# and bad options with exit 2.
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
has "^gyros +ARW deg/√h +B min deg/h +B fit deg/h +RRW deg/h/√h +GM σ deg/h +GM T s$"
has "^accelerometers +VRW µg/√Hz +B min µg +B fit µg +RRW µg/√s +GM σ µg +GM T s$"
for s in gyro_x gyro_y gyro_z accel_x accel_y accel_z; do has "^$s +estimate( +($num|-)){6}$"; done
has "^ +truth +0\.002 +$num +$num +0 +0\.003 +3600$"
has "^ +truth +8 +$num +$num +0 +2 +3600$"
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
