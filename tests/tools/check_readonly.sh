#!/usr/bin/env bash
# check_readonly.sh RINS DIR: an --out folder where no file can be created fails at once with
# exit 2 naming the folder, before any work. The tests run as root, whom permission bits do not
# stop: the folder is made immutable (chattr +i, which stops root too); where that is not
# possible (a file system without the attribute, no CAP_LINUX_IMMUTABLE) the test is skipped (77).
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
ro=$dir/read_only
[[ -d $ro ]] && chattr -i "$ro" 2>/dev/null
rm -rf "$dir"
mkdir -p "$ro"
if [[ $(id -u) -ne 0 ]]; then
  chmod a-w "$ro"
else
  chattr +i "$ro" 2>/dev/null || { echo "check_readonly: chattr +i not possible here: skipped"; exit 77; }
  trap 'chattr -i "$ro"' EXIT
fi
if touch "$ro/probe" 2>/dev/null; then
  rm -f "$ro/probe"
  echo "check_readonly: cannot make a folder read-only here: skipped"
  exit 77
fi
for args in "smooth --duration-s 1800" "calibrate --duration-s 1800" "simulate --duration-s 1800"; do
  start=$(date +%s%N)
  # shellcheck disable=SC2086
  output=$("$rins" $args --out "$ro" 2>&1)
  code=$?
  elapsed_ms=$((($(date +%s%N) - start) / 1000000))
  printf '%s\n' "$output"
  [[ $code -eq 2 ]] || fail "$args: exit $code, expected 2"
  grep -Eq "^rins: error: output directory $ro is not writable" <<<"$output" || fail "$args: message"
  ((elapsed_ms < 2000)) || fail "$args: refused only after $elapsed_ms ms"
done
echo "check_readonly: ok"
