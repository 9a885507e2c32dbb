#!/usr/bin/env bash
# The arrows of docs/DESIGN.md §4 point downwards: every project include of a source file names a
# folder its layer may use. The build enforces the same through per-target include folders; this
# check also names the offending line, and covers the real-time core's ban on the simulator.
#   check_layering.sh <source root>
set -euo pipefail
cd "$1"
allowed() {  # the include prefixes a folder may use
  case $1 in
    rotation) echo "rotation/" ;;
    models) echo "models/ rotation/" ;;
    nav) echo "nav/ models/earth models/geodesy models/imu models/units rotation/" ;;
    filter) echo "filter/ekf filter/state_layout filter/layout_ops filter/error_model filter/propagation filter/calibration_filter filter/alignment filter/engine filter/gap_noise nav/ models/earth models/geodesy models/imu models/units rotation/" ;;
    filter/offline) echo "filter/ nav/ models/ rotation/" ;;
    filter/analysis) echo "filter/ nav/ models/ rotation/" ;;
    config) echo "config/ filter/ nav/ models/ rotation/" ;;
    tools) echo "tools/ config/ filter/ nav/ models/ rotation/" ;;
  esac
}
bad=0
while IFS= read -r -d '' f; do
  dir=$(dirname "$f")
  case $dir in tools/python) dir=tools ;; esac
  ok=$(allowed "$dir")
  [[ -z $ok ]] && continue
  # the simulator is not part of the real-time core, whatever models/ allows
  [[ $dir == models && $(basename "$f") != simulator.* ]] && ok="models/earth models/geodesy models/imu models/units rotation/"
  while IFS=: read -r line inc; do
    inc=${inc#*\"}; inc=${inc%%\"*}
    [[ $inc == */* ]] || continue
    [[ $dir == filter/offline && $inc == filter/analysis/* ]] && { echo "$f:$line: includes $inc (offline methods do not use the analyses)"; bad=1; continue; }
    [[ $dir == filter/analysis && $inc == filter/offline/* ]] && { echo "$f:$line: includes $inc (the analyses do not use the offline methods)"; bad=1; continue; }
    hit=0
    for p in $ok; do [[ $inc == "$p"* ]] && hit=1; done
    if ((hit == 0)); then echo "$f:$line: includes $inc, above its layer ($dir may use: $ok)"; bad=1; fi
  done < <(grep -n '^#include "' "$f" || true)
done < <(find rotation models nav filter config tools -name '*.[ch]pp' -print0)
if ((bad)); then exit 1; fi
echo "layering: every include points downwards"
