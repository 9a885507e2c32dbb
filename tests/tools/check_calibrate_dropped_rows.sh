#!/usr/bin/env bash
# check_calibrate_dropped_rows.sh RINS DIR: a 10-minute log with 77 rows deleted (lost samples:
# each takes its increments with it), accepted with --max-interval-ratio 0. `rins calibrate` must
# not abort: it prints the whole table (online and smoothed columns), writes every file, and says
# through the model verdict (exit 4) that its error model does not fit such a log — the lost
# velocity increments (g·dt each) look like a moving base to the ZUPTs.
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
rm -rf "$dir"
mkdir -p "$dir"
"$rins" simulate --duration-s 600 --out "$dir/sim" >/dev/null 2>&1 || fail "simulate failed"
# delete 77 rows, one every 150 rows from row 100 (deterministic)
awk 'NR == 1 || NR < 100 || (NR - 100) % 150 != 0 || ++n > 77' "$dir/sim/imu.csv" >"$dir/dropped.csv"
deleted=$(($(wc -l <"$dir/sim/imu.csv") - $(wc -l <"$dir/dropped.csv")))
[[ $deleted -eq 77 ]] || fail "deleted $deleted rows, expected 77"
# the reader refuses the gaps by default, naming the first
out=$("$rins" calibrate --log "$dir/dropped.csv" --config "$dir/sim/scenario.resolved.yaml" --out "$dir/refused" 2>&1)
code=$?
[[ $code -eq 2 ]] || fail "default reader: exit $code, expected 2"
grep -Eq "dropped\.csv:[0-9]+: time jump" <<<"$out" || fail "default reader: no time-jump message: $out"
# accepted with the check off: a whole, honest result
output=$("$rins" calibrate --log "$dir/dropped.csv" --config "$dir/sim/scenario.resolved.yaml" \
  --max-interval-ratio 0 --out "$dir/cal" 2>&1)
code=$?
printf '%s\n' "$output"
[[ $code -eq 4 ]] || fail "exit code $code, expected 4 (model does not fit)"
has() { grep -Eq -- "$1" <<<"$output" || fail "output does not match /$1/"; }
num='-?[0-9]+\.[0-9]+'
has "^dbeta_ax +$num +$num +$num +$num +"
has "^accel_bias_z +$num +$num +$num +$num +"
has "^model: does not fit"
if grep -Eqi -- "(^|[^a-z])(nan|inf)([^a-z]|$)" <<<"$output"; then fail "a non-finite number in the output"; fi
for f in states.csv calibration.yaml nav_prior.csv nav_final.csv smoothed_calibration.yaml scenario.resolved.yaml; do
  [[ -s $dir/cal/$f ]] || fail "no $f"
done
echo "check_calibrate_dropped_rows: ok"
