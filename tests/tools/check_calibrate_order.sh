#!/usr/bin/env bash
# check_calibrate_order.sh RINS DIR: the passes beside calibrate's filter (the navigation with the
# prior, the paper fit; on a second thread) fail as if they ran after the filter: their failure
# is held, the filter's own error comes first, and a held failure alone is reported after the
# filter's result. The log: 120 s simulated with the site's roll, read with roll_deg 180 (the
# IMU upside down for the scenario): the fit's axis check fails after 1 s, and every navigation
# sees 2 g too many upwards, so its speed passes 1000 m/s at 1000 / (2 · 9.80) = 51 s, the
# filter's first (its ZUPTs are all gated out).
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
rm -rf "$dir"
mkdir -p "$dir"

expect 0 "simulated 2400 samples" simulate --duration-s 120 --seed 5 --out "$dir/sim"
[[ $(grep -c '^  roll_deg: 0$' "$dir/sim/scenario.resolved.yaml") == 1 ]] || fail "expected one site roll_deg: 0"
sed 's/^  roll_deg: 0$/  roll_deg: 180/' "$dir/sim/scenario.resolved.yaml" >"$dir/flipped.yaml"
head -n 202 "$dir/sim/imu.csv" >"$dir/imu_10s.csv"

# 120 s: the fit fails at 1 s (held), the filter at 51 s: the filter's error is the run's
expect 1 "^rins: error: calibration filter at t = 5[01]\.[0-9]+ s: the speed 100[0-9.]+ m/s is beyond the 1000 m/s a base at rest can reach: the solution has diverged \(the last sample: .*imu\.csv:10[0-9][0-9];" \
  calibrate --log "$dir/sim/imu.csv" --config "$dir/flipped.yaml" --no-smooth --out "$dir/cal_120s"
! grep -q "paper fit" "$dir/out.txt" || fail "the held failure of the fit was reported before the filter's"
# 10 s: no navigation diverges; the fit's failure is reported after the filter's result (exit 2: bad input)
expect 2 "^rins: paper fit failed: fit: at rest the specific force over the first 1\.00 s points down in the site's frame" \
  calibrate --log "$dir/imu_10s.csv" --config "$dir/flipped.yaml" --no-smooth --out "$dir/cal_10s"
grep -q "^filter: 200 samples (10\.000 s)" "$dir/out.txt" || fail "no filter result before the fit's failure"
[[ -s $dir/cal_10s/nav_prior.csv && -s $dir/cal_10s/states.csv ]] || fail "the online outputs are missing"

echo "check_calibrate_order: ok"
