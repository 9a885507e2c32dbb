#!/usr/bin/env bash
# check_failed_run.sh RINS DIR DATA: a run that fails on a bad log row leaves the files of an
# earlier good run in the same --out byte-identical and no temporary file; a failed run into a
# new folder leaves no output file. Bad rows: tests/tools/data/bad_nan.csv (line 4) and a good
# simulated log with a NaN row appended (the failure comes at the very end of the pass).
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
data=$3
rm -rf "$dir"
mkdir -p "$dir"
run() {  # run EXPECTED_CODE ARGS...: rins ARGS, expecting that exit code
  local expected=$1
  shift
  "$rins" "$@" >"$dir/last.txt" 2>&1
  local code=$?
  [[ $code -eq $expected ]] || { cat "$dir/last.txt"; fail "rins $*: exit $code, expected $expected"; }
}
hashes() { (cd "$1" && find . -type f ! -name .rins.lock -print0 | sort -z | xargs -0 sha256sum); }
no_temporaries() {
  local left
  left=$(find "$1" -name '.*.tmp.*' -o -name '.rins.probe.*')
  [[ -z $left ]] || fail "temporaries left: $left"
}

run 0 simulate --duration-s 60 --seed 3 --out "$dir/sim"
bad=$dir/bad_at_end.csv
cp "$dir/sim/imu.csv" "$bad"
echo "60.05,nan,0,0,0,0,0,0,0" >>"$bad"

check() {  # check COMMAND OUT GOOD_ARGS...: a good run, then the bad logs into the same OUT
  local cmd=$1 out=$2
  shift 2
  run 0 "$cmd" "$@" --out "$out"
  local before
  before=$(hashes "$out")
  [[ -n $before ]] || fail "$cmd wrote nothing"
  for log in "$bad" "$data/bad_nan.csv"; do
    run 2 "$cmd" --log "$log" --out "$out"
    grep -Eq "rins: error: .*$(basename "$log"):[0-9]+: column 'dtheta_x': NaN|rins: error: .*$(basename "$log"):4: column 'dtheta_y': NaN" \
      "$dir/last.txt" || { cat "$dir/last.txt"; fail "$cmd --log $log: not the bad row's message"; }
    [[ $(hashes "$out") == "$before" ]] || fail "$cmd --log $log changed the files of the earlier run in $out"
    no_temporaries "$out"
  done
  run 2 "$cmd" --log "$bad" --out "$dir/new_$cmd"
  local files
  files=$(find "$dir/new_$cmd" -type f ! -name .rins.lock)
  [[ -z $files ]] || fail "$cmd: a failed run into a new folder left: $files"
}
check navigate "$dir/nav" --log "$dir/sim/imu.csv" --truth "$dir/sim/truth.csv"
check calibrate "$dir/cal" --log "$dir/sim/imu.csv" --no-smooth
check smooth "$dir/smooth" --log "$dir/sim/imu.csv" --iterations 1
echo "check_failed_run: ok"
