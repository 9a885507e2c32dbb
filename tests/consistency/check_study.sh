#!/usr/bin/env bash
# rins study over the paper's scheme and its X-locked contrast: the table and DIR/study.csv, and
# the physics it must show — with X locked Δβ is unobservable (docs/VALIDATION.md, observability),
# so the filter's σ of Δβ stays near its prior and the error with it, while the flips of the
# paper's scheme shrink it at least tenfold in 1300 s.
#   check_study.sh <rins> <out dir>
set -euo pipefail
rins=$1 out=$2
rm -rf "$out"
"$rins" study config/zhang2015.yaml config/zhang2015-x-locked.yaml --runs 2 --duration-s 1300 --out "$out" | tee "$out.txt"
grep -Eq '^zhang2015-x-locked +dbeta +arcsec' "$out.txt"
csv=$out/study.csv
[[ $(head -1 "$csv") == scenario,check,dof,unit,rms_error,rms_sigma,error_over_sigma,mean_anees,keff,test,passes ]]
[[ $(wc -l <"$csv") -eq $((1 + 2 * 8)) ]] || { echo "FAIL: expected 16 rows" >&2; exit 1; }
sigma() { awk -F, -v s="$1" -v c="$2" '$1 == s && $2 == c { print $6 }' "$csv"; }
paper=$(sigma zhang2015 dbeta) locked=$(sigma zhang2015-x-locked dbeta)
prior=$(awk '/dbeta_arcsec/ { print $2 }' config/zhang2015-x-locked.yaml | head -1)
echo "sigma(dbeta) at 1300 s: paper scheme $paper arcsec, X locked $locked arcsec (prior ${prior:-?} arcsec)"
awk -v p="$paper" -v l="$locked" 'BEGIN { exit !(l > 10 * p) }' || { echo "FAIL: X locked does not leave dbeta unobserved" >&2; exit 1; }
