#!/usr/bin/env bash
# peer_compare.sh [OPTIONS] -- PEER_COMMAND...: wall time of `rins calibrate` against a peer
# program over the same data, paired runs in turn, medians and their ratio.
#
# The data: the shipped scenario (config/zhang2015.yaml) simulated once by `rins simulate` at
# --rate-hz for --duration-s (default 1 h at 200 Hz), converted by `rins convert` to the peer's
# format (--peer-format, default kf-gins: the text format of KF-GINS) and to rins' own
# (--rins-format, default rins-bin). kf-gins and psins hold a fixed IMU only (no encoder
# angles), so for them the peer's data is the same scenario, seed, rate and length simulated
# with the gimbals at rest (rotation.start_dwell_s beyond the run): the same number of samples
# and noise, not the same rotation. Each run i of --runs times both commands, rins first when i
# is odd and the peer first when it is even (paired, alternating, so that a drift of the
# machine's load falls on both). In PEER_COMMAND the word {log} is replaced by the peer's data
# file and {out} by an empty output directory of that run.
#
# Options:
#   --rins PATH               the rins binary (default: rins on PATH)
#   --runs N                  pairs of runs (default 5)
#   --rate-hz R               sample rate of the data (default 200)
#   --duration-s S            length of the data (default 3600)
#   --propagation-rate-hz P   filter.propagation_rate_hz of the calibrate run (default: the
#                             scenario's, 10; 0 = every sample)
#   --rins-format F           format rins reads (rins-csv, rins-bin; default rins-bin)
#   --peer-format F           format written for the peer (kf-gins, psins, rins-csv, rins-bin)
#   --work DIR                where the data and outputs go (default: a temporary directory,
#                             removed at the end; a given DIR is kept and its data reused)
#   any other option before `--` is passed to `rins calibrate` (e.g. --no-smooth --no-fit)
#
# Example (a stand-in peer, since KF-GINS cannot be fetched here):
#   tests/bench/peer_compare.sh --rins build/tools/rins --no-smooth --no-fit -- \
#     build/tools/rins navigate --log {log} --log-format kf-gins --out {out}
# Prints one line per run and then: median wall time of each (s), the ratio rins / peer, and
# rins' samples per second. Exit 2 on bad usage, 1 when a command fails (its output is shown).
set -euo pipefail

usage() {
  sed -n '2,32p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

rins=rins runs=5 rate=200 duration=3600 prop="" rins_format=rins-bin peer_format=kf-gins work="" keep=0
calibrate_args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --rins) rins=${2:?--rins needs a path}; shift 2 ;;
    --runs) runs=${2:?--runs needs a number}; shift 2 ;;
    --rate-hz) rate=${2:?--rate-hz needs a number}; shift 2 ;;
    --duration-s) duration=${2:?--duration-s needs a number}; shift 2 ;;
    --propagation-rate-hz) prop=${2:?--propagation-rate-hz needs a number}; shift 2 ;;
    --rins-format) rins_format=${2:?--rins-format needs a format}; shift 2 ;;
    --peer-format) peer_format=${2:?--peer-format needs a format}; shift 2 ;;
    --work) work=${2:?--work needs a directory}; keep=1; shift 2 ;;
    -h|--help) usage ;;
    --) shift; break ;;
    *) calibrate_args+=("$1"); shift ;;
  esac
done
peer=("$@")
[[ ${#peer[@]} -gt 0 ]] || { echo "peer_compare.sh: no peer command after --" >&2; usage; }
[[ $runs =~ ^[1-9][0-9]*$ ]] || { echo "peer_compare.sh: --runs must be a positive integer, not '$runs'" >&2; exit 2; }
for v in "$rate" "$duration" ${prop:+"$prop"}; do
  [[ $v =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "peer_compare.sh: '$v' is not a number" >&2; exit 2; }
done
command -v "$rins" >/dev/null || { echo "peer_compare.sh: rins binary '$rins' not found" >&2; exit 2; }

here=$(cd "$(dirname "$0")" && pwd)
scenario_in=$here/../../config/zhang2015.yaml
if [[ -z $work ]]; then
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work"

# run CMD...: runs it quietly; on failure shows its output and exits 1
run() {
  if ! "$@" >"$work/cmd.log" 2>&1; then
    echo "peer_compare.sh: failed: $*" >&2
    cat "$work/cmd.log" >&2
    exit 1
  fi
}
# the scenario with the rate (and the propagation rate) changed: exactly one line each
edit_scenario() {  # in out
  local n_rate n_prop
  n_rate=$(grep -c '^  rate_hz: ' "$1" || true)
  n_prop=$(grep -c '^  propagation_rate_hz: ' "$1" || true)
  [[ $n_rate == 1 && $n_prop == 1 ]] || { echo "peer_compare.sh: $1: expected one sim rate_hz and one filter propagation_rate_hz line" >&2; exit 1; }
  sed -e "s/^  rate_hz: .*/  rate_hz: $rate/" ${prop:+-e "s/^  propagation_rate_hz: .*/  propagation_rate_hz: $prop/"} "$1" >"$2"
}

data=$work/data_${rate}hz_${duration}s
if [[ ! -f $data/done ]]; then
  rm -rf "$data"
  mkdir -p "$data"
  edit_scenario "$scenario_in" "$data/scenario.yaml"
  run "$rins" simulate --config "$data/scenario.yaml" --duration-s "$duration" --out "$data/sim"
  run "$rins" convert --log "$data/sim/imu.csv" --out-format "$rins_format" --out "$data/rins.log"
  peer_sim=$data/sim
  if [[ $peer_format == kf-gins || $peer_format == psins ]]; then
    [[ $(grep -c '^  start_dwell_s: ' "$data/scenario.yaml" || true) == 1 ]] ||
      { echo "peer_compare.sh: $scenario_in: expected one rotation start_dwell_s line" >&2; exit 1; }
    sed "s/^  start_dwell_s: .*/  start_dwell_s: $(awk -v d="$duration" 'BEGIN { print d + 1 }')/" \
      "$data/scenario.yaml" >"$data/scenario_fixed.yaml"
    run "$rins" simulate --config "$data/scenario_fixed.yaml" --duration-s "$duration" --out "$data/sim_fixed"
    peer_sim=$data/sim_fixed
  fi
  run "$rins" convert --log "$peer_sim/imu.csv" --out-format "$peer_format" --out "$data/peer.log"
  rm -f "$data"/sim*/truth.csv "$data/sim_fixed/imu.csv"
  touch "$data/done"
fi
# the calibrate run's scenario: the simulated one, with --propagation-rate-hz if given
edit_scenario "$data/sim/scenario.resolved.yaml" "$work/calibrate.yaml"
samples=$(awk -v r="$rate" -v d="$duration" 'BEGIN { printf "%.0f", r * d }')

peer_words=()
time_cmd() {  # name: seconds of one run into $t
  local out=$work/out_$1
  rm -rf "$out"
  local start end
  if [[ $1 == rins ]]; then
    start=$(date +%s.%N)
    run "$rins" calibrate --config "$work/calibrate.yaml" --log "$data/rins.log" --log-format "$rins_format" \
      --out "$out" ${calibrate_args[@]+"${calibrate_args[@]}"}
    end=$(date +%s.%N)
  else
    mkdir -p "$out"
    peer_words=()
    for w in "${peer[@]}"; do
      w=${w//\{log\}/$data/peer.log}
      peer_words+=("${w//\{out\}/$out}")
    done
    start=$(date +%s.%N)
    run "${peer_words[@]}"
    end=$(date +%s.%N)
  fi
  t=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.3f", b - a }')
}

echo "data: $samples samples ($rate Hz, $duration s); rins reads $rins_format, the peer $peer_format"
echo "rins: $rins calibrate ${calibrate_args[*]:-} (propagation_rate_hz ${prop:-of the scenario})"
echo "peer: ${peer[*]}"
printf '%4s %10s %10s %8s\n' run rins_s peer_s first
rins_times=() peer_times=()
for ((i = 1; i <= runs; i++)); do
  if ((i % 2 == 1)); then
    time_cmd rins; tr=$t; time_cmd peer; tp=$t; first=rins
  else
    time_cmd peer; tp=$t; time_cmd rins; tr=$t; first=peer
  fi
  rins_times+=("$tr") peer_times+=("$tp")
  printf '%4d %10s %10s %8s\n' "$i" "$tr" "$tp" "$first"
done
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
mr=$(median "${rins_times[@]}")
mp=$(median "${peer_times[@]}")
awk -v r="$mr" -v p="$mp" -v n="$samples" 'BEGIN {
  printf "median rins %.3f s, peer %.3f s, ratio rins/peer %.3f, rins %.0f samples/s\n", r, p, (p > 0 ? r / p : 0), (r > 0 ? n / r : 0)
}'
