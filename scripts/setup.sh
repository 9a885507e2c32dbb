#!/usr/bin/env bash
# Set up, build and (optionally) run or test rins. Idempotent: installs only the missing Debian/
# Ubuntu packages, then configures and builds in ./build (Release).
#
#   scripts/setup.sh          install the dependencies and build
#   scripts/setup.sh run      ... then run the main job: the online calibration of the default scenario (rins calibrate)
#   scripts/setup.sh test     ... then run the test suite (ctest)
set -euo pipefail

mode=${1:-build}
case $mode in
  build | run | test) ;;
  -h | --help)
    sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
    ;;
  *)
    echo "setup.sh: unknown mode '$mode' (expected: build, run or test)" >&2
    exit 2
    ;;
esac

cd "$(dirname "${BASH_SOURCE[0]}")/.."

packages=(build-essential cmake libeigen3-dev libgeographiclib-dev libsuitesparse-dev libyaml-cpp-dev
  libcli11-dev libgtest-dev libbenchmark-dev libnlopt-cxx-dev pybind11-dev python3-dev python3-numpy
  libopenmpi-dev openmpi-bin python3-matplotlib zlib1g-dev)  # zlib: the CRC-32 of the rins-bin log (tools/bin_log.cpp); matplotlib: the figures of rins plot / --plots (tools/plot/rins_plot.py)
# libopenmpi-dev/openmpi-bin: Monte Carlo over processes (`mpirun -np N rins consistency`); optional
# at build time (CMake builds without MPI when it is not found), installed here so that the build
# has it and the test cli_consistency_mpi runs instead of skipping.
# The test suite's short fuzzing campaign (tests/fuzz, test fuzz_short) needs clang and libFuzzer;
# the report test (tests/plot, plot_report_chromium) loads report.html in headless Chromium.
if [[ $mode == test ]]; then
  packages+=(clang libclang-rt-14-dev chromium)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg -s "$p" 2>/dev/null | grep -q '^Status: install ok installed'; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} > 0)); then
  echo "setup.sh: installing ${missing[*]}" >&2
  sudo=()
  if [[ $(id -u) -ne 0 ]]; then
    sudo=(sudo)
  fi
  "${sudo[@]}" apt-get update
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"

case $mode in
  run) ./build/tools/rins calibrate ;;
  test) ctest --test-dir build --output-on-failure -j2 ;;
  build) ;;
esac
