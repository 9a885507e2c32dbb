#!/usr/bin/env bash
# `rins consistency` (or another command given) under mpirun against the threaded run in one
# process: the printed summary and every output file must be identical, bit for bit, except the
# wall time printed, a measurement. Skips (exit 77) where mpirun is not installed or rins
# was built without MPI.
#   check_mpi.sh <rins> <built with MPI: 1|0> <out dir> <ranks> <command> [args...]
set -euo pipefail
rins=$1 built=$2 out=$3 ranks=$4
shift 4
[[ $built == 1 ]] || { echo "SKIP: rins built without MPI (libopenmpi-dev not found by CMake)"; exit 77; }
command -v mpirun >/dev/null || { echo "SKIP: mpirun not installed (openmpi-bin)"; exit 77; }
rm -rf "$out"
mkdir -p "$out"
mpi=(mpirun -np "$ranks" --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
# the threaded run: one process, two threads
OMPI_COMM_WORLD_SIZE='' "$rins" "$@" --threads 2 --out "$out/threads" >"$out/threads.txt" 2>"$out/threads.err" &&
  rc_threads=0 || rc_threads=$?
"${mpi[@]}" "$rins" "$@" --threads 1 --out "$out/mpi" >"$out/mpi.txt" 2>"$out/mpi.err" && rc_mpi=0 || rc_mpi=$?
echo "exit status: threads $rc_threads, mpirun -np $ranks $rc_mpi"
if [[ $rc_threads -ne $rc_mpi ]]; then
  cat "$out/mpi.err" >&2
  exit 1
fi
strip() { sed -e "s#$out/\(threads\|mpi\)/#OUT/#g" -e 's/wall time [0-9.]* s/wall time X s/' -e 's/[0-9.]* s wall time/X s wall time/' "$1"; }
if ! diff <(strip "$out/threads.txt") <(strip "$out/mpi.txt"); then
  echo "FAIL: the printed summaries differ" >&2
  exit 1
fi
n=0
for f in "$out/threads"/*; do
  name=$(basename "$f")
  if ! cmp "$f" "$out/mpi/$name"; then
    echo "FAIL: $name differs" >&2
    exit 1
  fi
  n=$((n + 1))
done
[[ $(ls "$out/mpi" | wc -l) -eq $n ]] || { echo "FAIL: not the same files" >&2; exit 1; }
[[ $(grep -c . "$out/threads.txt") -gt 3 ]] || { echo "FAIL: no summary" >&2; exit 1; }
echo "identical: summary ($(grep -c . "$out/threads.txt") lines, the wall time apart) and $n files"
sed -n '1p;$p' "$out/mpi.txt"
