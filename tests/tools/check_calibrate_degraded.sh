#!/usr/bin/env bash
# check_calibrate_degraded.sh RINS DIR CONFIG: `rins calibrate` with a scenario on which the batch
# smoother's CHOLMOD factorization fails (CONFIG: an initial position σ of 100 km) still prints
# the online table with the smoothed column `-`, says which stage failed and why, writes and
# commits the online files, and exits 1.
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
config=$3
rm -rf "$dir"
output=$("$rins" calibrate --config "$config" --smoother batch --duration-s 20 --out "$dir" 2>&1)
code=$?
printf '%s\n' "$output"
[[ $code -eq 1 ]] || fail "exit code $code, expected 1"
has() { grep -Eq -- "$1" <<<"$output" || fail "output does not match /$1/"; }
num='-?[0-9]+\.[0-9]+'
has "^parameter +truth +online +±3σ +smoothed +±3σ +paper fit +±3σ +unit$"
has "^dbeta_ax +$num +$num +$num +- +"
has "^rins: smoother failed: batch smoother: CHOLMOD factorization failed.*; the online result above stands$"
for f in states.csv calibration.yaml nav_prior.csv nav_final.csv scenario.resolved.yaml; do
  [[ -s $dir/$f ]] || fail "no $f"
done
[[ ! -e $dir/smoothed_calibration.yaml ]] || fail "smoothed_calibration.yaml written although the smoother failed"
[[ -z $(find "$dir" -name '.*.tmp.*') ]] || fail "temporaries left"
echo "check_calibrate_degraded: ok"
