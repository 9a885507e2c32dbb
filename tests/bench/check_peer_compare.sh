#!/usr/bin/env bash
# check_peer_compare.sh RINS: tests/bench/peer_compare.sh with a stand-in peer (rins navigate
# reading the kf-gins conversion) over 10 min of 200 Hz data, 3 paired runs: one line per run,
# the order alternating, the medians of those lines and their ratio; bad usage exits 2.
set -euo pipefail
rins=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "check_peer_compare: $*" >&2; cat "$work/out" >&2 || true; exit 1; }

"$here/peer_compare.sh" --rins "$rins" --runs 3 --duration-s 600 --work "$work/w" --no-smooth --no-fit -- \
  "$rins" navigate --log {log} --log-format kf-gins --out {out} >"$work/out" 2>&1 || fail "exit status $?"
grep -q '^data: 120000 samples (200 Hz, 600 s); rins reads rins-bin, the peer kf-gins$' "$work/out" || fail "no data line"
# the runs: three, rins first in runs 1 and 3, the peer first in run 2, positive times
awk '$1 ~ /^[0-9]+$/ { n++; if ($2 <= 0 || $3 <= 0) bad = 1; if ($4 != (($1 % 2) ? "rins" : "peer")) bad = 1 }
     END { exit !(n == 3 && !bad) }' "$work/out" || fail "run lines"
# the medians are those of the run lines, the ratio their quotient
awk '$1 ~ /^[0-9]+$/ { r[++n] = $2; p[n] = $3 }
     /^median/ { mr = $3; mp = $6; ratio = $10; sps = $12 }
     function med(a,   i, j, t) { for (i = 1; i <= 3; i++) for (j = i + 1; j <= 3; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t } return a[2] }
     END { m1 = med(r); m2 = med(p); exit !(mr == m1 && mp == m2 && (ratio - m1 / m2) ^ 2 < 1e-6 && (sps - 120000 / m1) ^ 2 < 1 + 1e-6 * sps ^ 2) }' \
  "$work/out" || fail "medians or ratio"
# the peer really ran on the kf-gins file, rins really calibrated
[[ -s $work/w/out_peer/nav.csv && -s $work/w/out_rins/states.csv ]] || fail "outputs missing"
# bad usage: exit 2 with a message
set +e
"$here/peer_compare.sh" --rins "$rins" >"$work/out" 2>&1; [[ $? == 2 ]] || fail "no peer: not exit 2"
"$here/peer_compare.sh" --rins "$rins" --runs 0 -- true >"$work/out" 2>&1; [[ $? == 2 ]] || fail "--runs 0: not exit 2"
"$here/peer_compare.sh" --rins "$rins" --rate-hz fast -- true >"$work/out" 2>&1; [[ $? == 2 ]] || fail "--rate-hz fast: not exit 2"
grep -q "'fast' is not a number" "$work/out" || fail "no message for --rate-hz fast"
echo "check_peer_compare: ok"
