#!/usr/bin/env bash
# smooth_scale.sh RINS [HOURS...]: time and peak memory of `rins smooth` on the shipped scenario
# for runs of the given lengths (default 1 6 24 h of 20 Hz data), one line each, to show how they
# grow, with the CPU time beside the wall time (on a shared machine the wall time is the load's).
# Needs GNU time (/usr/bin/time). Extra options for `rins smooth` (e.g. --method batch) in SMOOTH_ARGS.
set -euo pipefail
rins=$1
shift
hours=("$@")
[[ ${#hours[@]} -gt 0 ]] || hours=(1 6 24)
out=$(mktemp -d)
printf '%6s %10s %10s %10s %12s %12s %12s %12s\n' hours wall_s cpu_s peak_MB s_per_h MB_per_h unknowns factorize_s
for h in "${hours[@]}"; do
  d=$(awk -v h="$h" 'BEGIN { print h * 3600 }')
  # shellcheck disable=SC2086
  /usr/bin/time -f '%e %U %M' -o "$out/time" "$rins" smooth --duration-s "$d" ${SMOOTH_ARGS:-} --out "$out/smooth_$h" >"$out/log" 2>&1
  read -r wall cpu kb <"$out/time"
  # the last iteration's line of smoother.csv: unknowns, factorize time
  last=$(tail -1 "$out/smooth_$h/smoother.csv")
  unknowns=$(cut -d, -f3 <<<"$last")
  fact=$(cut -d, -f8 <<<"$last")
  awk -v h="$h" -v w="$wall" -v c="$cpu" -v kb="$kb" -v n="$unknowns" -v f="$fact" \
    'BEGIN { printf "%6s %10.1f %10.1f %10.0f %12.1f %12.0f %12d %12.2f\n", h, w, c, kb / 1024, w / h, kb / 1024 / h, n, f }'
done
rm -rf "$out"
