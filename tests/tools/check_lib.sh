# Sourced first by the tests/tools/check_*.sh scripts (RINS DIR [...]): rins, the binary, and dir,
# the script's output folder (expect needs it to exist), from their first two arguments; fail;
# expect.
set -uo pipefail
rins=$1
dir=$2
fail() {  # fail MESSAGE: the script's name and MESSAGE on stderr, exit 1
  echo "$(basename "$0" .sh): $*" >&2
  exit 1
}
expect() {  # expect CODE REGEX ARGS...: rins ARGS exits CODE, its output (shown) matches REGEX
  local code=$1 regex=$2
  shift 2
  "$rins" "$@" >"$dir/out.txt" 2>&1
  local got=$?
  cat "$dir/out.txt"
  [[ $got -eq $code ]] || fail "rins $*: exit $got, expected $code"
  grep -Eq -- "$regex" "$dir/out.txt" || fail "rins $*: output does not match /$regex/"
}
