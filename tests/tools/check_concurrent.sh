#!/usr/bin/env bash
# check_concurrent.sh RINS DIR: while one `rins calibrate` writes into DIR, a second run into DIR
# fails at once with exit 2 naming the first; the first then completes with all its files.
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
rm -rf "$dir"
"$rins" calibrate --duration-s 3600 --no-smooth --no-fit --out "$dir" >"$dir.first.txt" 2>&1 &
first=$!
for _ in $(seq 200); do  # until the first holds the lock
  grep -q "pid $first)" "$dir/.rins.lock" 2>/dev/null && break
  sleep 0.05
done
grep -q "pid $first)" "$dir/.rins.lock" 2>/dev/null || fail "the first run did not take the lock"
start=$(date +%s%N)
second=$("$rins" calibrate --duration-s 60 --no-smooth --no-fit --out "$dir" 2>&1)
code=$?
elapsed_ms=$((($(date +%s%N) - start) / 1000000))
printf '%s\n' "$second"
kill -0 "$first" 2>/dev/null || fail "the first run ended before the second was refused (make it longer)"
[[ $code -eq 2 ]] || fail "second run: exit $code, expected 2"
grep -Eq "^rins: error: $dir is in use by rins calibrate \(pid $first\)" <<<"$second" ||
  fail "second run: the message does not name the first"
((elapsed_ms < 5000)) || fail "second run took $elapsed_ms ms to be refused"
wait "$first"
code=$?
cat "$dir.first.txt"
[[ $code -eq 0 ]] || fail "first run: exit $code"
for f in states.csv calibration.yaml nav_prior.csv nav_final.csv scenario.resolved.yaml; do
  [[ -s $dir/$f ]] || fail "first run: no $f"
done
rows=$(($(wc -l <"$dir/states.csv") - 1))
[[ $rows -eq 36001 ]] || fail "states.csv has $rows rows, expected 36001"
[[ $(wc -l <"$dir/nav_final.csv") -eq 72002 ]] || fail "nav_final.csv is not complete"
[[ -z $(find "$dir" -name '.*.tmp.*') ]] || fail "temporaries left"
echo "check_concurrent: ok (refused in $elapsed_ms ms)"
