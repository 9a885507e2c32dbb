#!/usr/bin/env bash
# The installed package in use, as a host would use it:
#   run_embed.sh <rins build dir> <rins binary> <work dir>
# 1. cmake --install into a clean prefix; 2. configure and build tests/embed against it (nothing
# else of the build tree is visible); 3. the host's link line and its binary name no CHOLMOD,
# NLopt, yaml-cpp or CLI11; 4. on the shipped scenario's log its estimates equal those of
# `rins calibrate --no-smooth --no-fit`, to the last printed digit.
set -euo pipefail
build=$1 rins=$2 work=$3
src=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
rm -rf "$work" && mkdir -p "$work"
prefix=$work/prefix

cmake --install "$build" --prefix "$prefix" >"$work/install.log"
test -f "$prefix/include/rins/filter/engine.hpp" || { echo "FAIL: engine.hpp not installed"; exit 1; }
test -f "$prefix/lib/cmake/rins/rinsConfig.cmake" || test -f "$prefix/lib64/cmake/rins/rinsConfig.cmake" ||
  { echo "FAIL: no rinsConfig.cmake under $prefix/lib*/cmake/rins"; exit 1; }

cmake -S "$src" -B "$work/host" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >"$work/configure.log"
cmake --build "$work/host" -j2 >"$work/build.log"
host=$work/host/embed_host

# what the host links: the exported link line of its build, and the shared objects of its binary
link=$(cat "$work/host/CMakeFiles/embed_host.dir/link.txt")
flags=$(cat "$work/host/CMakeFiles/embed_host.dir/flags.make")
echo "host link line: $link"
ldd "$host" >"$work/ldd.txt"
for bad in cholmod suitesparse nlopt yaml CLI11 amd colamd camd ccolamd; do
  if grep -qi "$bad" <<<"$link $flags" || grep -qi "$bad" "$work/ldd.txt"; then
    echo "FAIL: the host links $bad"; grep -i "$bad" "$work/ldd.txt" || true; exit 1
  fi
done
grep -q "librins_filter.a" <<<"$link" || { echo "FAIL: rins_filter not on the link line"; exit 1; }
echo "host links no CHOLMOD, NLopt, yaml-cpp or CLI11; shared objects: $(awk '{print $1}' "$work/ldd.txt" | tr '\n' ' ')"

# the same log through the CLI and through the host
"$rins" simulate --out "$work/sim" >/dev/null
"$rins" calibrate --log "$work/sim/imu.csv" --no-smooth --no-fit --out "$work/cal" >"$work/cli.txt"
"$host" "$work/sim/imu.csv" >"$work/host.txt"
cat "$work/host.txt"
# rows: name estimate ±3σ; the CLI names the drift rows gyro_drift_*, the state gyro_bias_*
extract() { awk '$1 ~ /^(dbeta_a[xy]|lever_[yz]_[yz]|gyro_(drift|bias)_[xyz]|accel_bias_[xyz])$/ {sub("gyro_drift", "gyro_bias", $1); print $1, $2, $3}' "$1" | sort; }
extract "$work/cli.txt" >"$work/cli.rows"
extract "$work/host.txt" >"$work/host.rows"
n=$(wc -l <"$work/cli.rows")
[[ $n -eq 12 ]] || { echo "FAIL: expected 12 calibration rows from rins calibrate, got $n"; cat "$work/cli.txt"; exit 1; }
if ! diff "$work/cli.rows" "$work/host.rows"; then
  echo "FAIL: the host's estimates differ from rins calibrate's (< cli, > host)"; exit 1
fi
grep -q "^model: fits" "$work/host.txt" || { echo "FAIL: the model verdict on the shipped scenario is not 'fits'"; exit 1; }
# the site attitude not known: the host's Aligner → Engine and rins calibrate --align give the same
"$rins" calibrate --log "$work/sim/imu.csv" --align 120 --no-smooth --no-fit --out "$work/cal_align" >"$work/cli_align.txt"
"$host" "$work/sim/imu.csv" 120 >"$work/host_align.txt"
extract "$work/cli_align.txt" >"$work/cli_align.rows"
extract "$work/host_align.txt" >"$work/host_align.rows"
[[ $(wc -l <"$work/cli_align.rows") -eq 12 ]] || { echo "FAIL: --align: expected 12 rows"; cat "$work/cli_align.txt"; exit 1; }
if ! diff "$work/cli_align.rows" "$work/host_align.rows"; then
  echo "FAIL: --align: the host's estimates differ from rins calibrate --align's (< cli, > host)"; exit 1
fi
echo "embed: the installed package builds, links only the core, and gives rins calibrate's estimates ($n rows, every printed digit; also aligned, --align 120)"
