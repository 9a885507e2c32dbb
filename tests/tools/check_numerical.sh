#!/usr/bin/env bash
# check_numerical.sh RINS DIR: no silent garbage (issue 13). Logs whose every row passes the
# reader's checks, yet on which the computation fails, end the run with exit 1 and a message
# saying what failed, when and at which log line, and leave an earlier good result in the same
# --out byte-identical:
#   - navigate: every row after t0 at 49 g along dvel_x (inside the 50 g plausibility limit): the
#     solution's speed passes 1000 m/s (before: exit 0 and a summary of a base at 28 km/s);
#   - navigate: a log sampled every 1e300 s with zero increments (rates and forces of zero are
#     plausible, and so is any interval): the Earth's rotation over one interval makes the
#     attitude NaN (before: exit 0 and nav.csv full of nan);
#   - calibrate: one row at a covariance epoch with dvel = 1e300 m/s, the specific-force check
#     switched off (--max-specific-force-g 0, an accepted option): the covariance overflows
#     (before: exit 0, a table of NaN and only a count of covariance health failures).
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
rm -rf "$dir"
mkdir -p "$dir"
hashes() { (cd "$1" && find . -type f ! -name .rins.lock -print0 | sort -z | xargs -0 sha256sum); }
expect() {  # expect CODE REGEX ARGS...: rins ARGS exits CODE, stdout+stderr match REGEX, no nan/inf on stdout
  local code=$1 regex=$2
  shift 2
  "$rins" "$@" >"$dir/stdout.txt" 2>"$dir/stderr.txt"
  local got=$?
  cat "$dir/stdout.txt" "$dir/stderr.txt"
  [[ $got -eq $code ]] || fail "rins $*: exit $got, expected $code"
  grep -Eq -- "$regex" "$dir/stdout.txt" "$dir/stderr.txt" || fail "rins $*: output does not match /$regex/"
  ! grep -Eiq '(^|[^A-Za-z0-9_./])[-+]?\.?(nan|inf)([^A-Za-z0-9_/]|$)' "$dir/stdout.txt" ||
    fail "rins $*: a non-finite number on stdout"
}

expect 0 "simulated 200 samples" simulate --duration-s 10 --seed 5 --out "$dir/sim"
log=$dir/sim/imu.csv
config=$dir/sim/scenario.resolved.yaml

# every row after t0 at 49 g along x (dt = 0.05 s: 0.05 * 49 * 9.80665 m/s per row)
awk -F, -v OFS=, 'NR > 2 { $5 = 0.05 * 49 * 9.80665 } { print }' "$log" >"$dir/force_49g.csv"
expect 0 "navigated 201 rows" navigate --log "$log" --config "$config" --out "$dir/nav"
before=$(hashes "$dir/nav")
expect 1 "^rins: error: navigation \(nav\.csv\) at t = [0-9.]+ s: the speed [0-9.]+ m/s is beyond the 1000 m/s a base at rest can reach: the solution has diverged \(the last sample: .*force_49g\.csv:[0-9]+; it and the rows before it passed the log checks\)$" \
  navigate --log "$dir/force_49g.csv" --config "$config" --out "$dir/nav"
[[ $(hashes "$dir/nav") == "$before" ]] || fail "the refused navigate changed the files of the earlier run"
[[ -z $(find "$dir/nav" -name '.*.tmp.*') ]] || fail "temporaries left"

# sampled every 1e300 s, increments zero, encoders still
awk -F, -v OFS=, 'NR == 1 { print; next } { $1 = (NR - 2) * 1e300; for (i = 2; i <= 7; ++i) $i = 0; $8 = 0; $9 = 0; print }' \
  "$log" >"$dir/huge_dt.csv"
expect 1 "^rins: error: navigation \(nav\.csv\) at t = 1e\+300 s: the attitude quaternion is not finite \(the last sample: .*huge_dt\.csv:3;" \
  navigate --log "$dir/huge_dt.csv" --config "$config" --out "$dir/nav_huge_dt"

# dvel = 1e300 on the row of t = 1 s (a covariance epoch at the shipped 10 Hz), plausibility of forces off
awk -F, -v OFS=, '$1 == "1" { $5 = 1e300; $6 = 1e300; $7 = 1e300 } { print }' "$log" >"$dir/force_1e300.csv"
grep -q '^1,1e+300,' "$dir/force_1e300.csv" || grep -q '^1,.*1e+300' "$dir/force_1e300.csv" || fail "no row at t = 1 s in $log"
expect 0 "^filter: 200 samples" calibrate --log "$log" --config "$config" --no-smooth --no-fit --out "$dir/cal"
before=$(hashes "$dir/cal")
expect 1 "^rins: error: calibration filter at t = 1 s: covariance unhealthy after propagation at t = 1\.0+: non-finite entries.*: the covariance is no longer positive definite.*\(the last sample: .*force_1e300\.csv:22;" \
  calibrate --log "$dir/force_1e300.csv" --config "$config" --no-smooth --no-fit --max-specific-force-g 0 --out "$dir/cal"
[[ $(hashes "$dir/cal") == "$before" ]] || fail "the refused calibrate changed the files of the earlier run"

echo "check_numerical: ok"
