#!/usr/bin/env bash
# A libFuzzer campaign on the fuzz targets of tests/fuzz:
#
#   run_fuzz.sh <build dir> <seconds per target> [target...]
#   (targets: imu_log truth scenario bin_log text_logs; default all)
#
# Configures and builds a separate clang tree in <build dir> (-DRINS_FUZZ=ON, every target
# compiled with -fsanitize=fuzzer-no-link,address,undefined; only the libraries the targets
# need), then runs each target for the given time on a copy of its seed corpus
# (tests/fuzz/corpus/<target>/; new inputs go to <build dir>/run/<target>/corpus, findings to
# <build dir>/run/<target>/). Prints executions, exec/s and coverage per target. Exit 0: no
# crash, sanitizer report, leak, timeout or out-of-memory; 1: a finding (its log is printed);
# 77: clang++ or the libFuzzer runtime is not installed (nothing run). Extra libFuzzer flags can
# be given in RINS_FUZZ_FLAGS (e.g. "-runs=1000000"). Builds with -j${RINS_FUZZ_JOBS:-2}.
set -euo pipefail

if (($# < 2)); then
  sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
build=$1 seconds=$2
shift 2
targets=("$@")
((${#targets[@]} > 0)) || targets=(imu_log truth scenario bin_log text_logs)
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
mkdir -p "$build"
build=$(cd "$build" && pwd)

# clang++ and libFuzzer present: a trivial target must compile and link with the flags we use.
probe=$build/probe
mkdir -p "$probe"
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' >"$probe/probe.cpp"
if ! command -v clang++ >/dev/null ||
  ! clang++ -fsanitize=fuzzer,address,undefined "$probe/probe.cpp" -o "$probe/probe" >"$probe/log" 2>&1; then
  echo "skipped: clang/libFuzzer not installed (need clang and libclang-rt-14-dev)"
  exit 77
fi

t0=$SECONDS
echo "fuzz: configuring and building $build (clang, libFuzzer, ASan, UBSan)"
if ! cmake -S "$src" -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DRINS_FUZZ=ON -DRINS_SANITIZE=address,undefined \
  -DRINS_BUILD_TESTS=OFF -DRINS_BUILD_BENCHMARKS=OFF -DRINS_BUILD_PYTHON=OFF >"$build/configure.log" 2>&1; then
  cat "$build/configure.log"
  echo "FAIL: configuring the fuzz build"
  exit 1
fi
if ! cmake --build "$build" -j"${RINS_FUZZ_JOBS:-2}" --target "${targets[@]/#/fuzz_}" >"$build/build.log" 2>&1; then
  tail -n 50 "$build/build.log"
  echo "FAIL: building the fuzz targets"
  exit 1
fi
echo "fuzz: built in $((SECONDS - t0)) s"

# halt_on_error etc.: a sanitizer report is a crash. detect_leaks: a leak is a finding too.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
summary=()
for t in "${targets[@]}"; do
  exe=$build/tests/fuzz/fuzz_$t
  seeds=$src/tests/fuzz/corpus/$t
  work=$build/run/$t
  rm -rf "$work"
  mkdir -p "$work/corpus"
  cp "$seeds"/* "$work/corpus/"
  echo "fuzz: $t for $seconds s on $(ls "$seeds" | wc -l) seeds"
  rc=0
  # shellcheck disable=SC2086
  (cd "$work" && "$exe" -max_total_time="$seconds" -print_final_stats=1 -timeout=20 -rss_limit_mb=2048 \
    -artifact_prefix="$work/" ${RINS_FUZZ_FLAGS:-} corpus) >"$work/fuzz.log" 2>&1 || rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/fuzz.log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$work/fuzz.log" | tail -n 1)
  cov=$(grep -Eo 'cov: [0-9]+ ft: [0-9]+' "$work/fuzz.log" | tail -n 1 || true)
  corpus=$(grep -Eo 'corp: [0-9]+/[0-9]+[a-zA-Z]*' "$work/fuzz.log" | tail -n 1 || true)
  line="$t: ${runs:-?} executions, ${rate:-?} exec/s, ${cov:-cov ?}, ${corpus:-corp ?}"
  if ((rc != 0)); then
    echo "---- $work/fuzz.log (last 60 lines)"
    tail -n 60 "$work/fuzz.log"
    echo "----"
    line+=" FAILED (exit $rc; inputs: $(ls "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-* 2>/dev/null | tr '\n' ' '))"
    status=1
  fi
  echo "fuzz: $line"
  summary+=("$line")
done
echo "fuzz: summary ($seconds s per target, total $((SECONDS - t0)) s)"
printf '  %s\n' "${summary[@]}"
exit $status
