#!/usr/bin/env bash
# run_plots.sh RINS OUT CASE: the figures of `--plots` and `rins plot` (tools/plot.hpp, issue 11).
#   calibrate      rins calibrate --plots (1300 s: two X flips, a whole Z-down period): every figure,
#                  report.html with the table; the outputs equal those of the same run without --plots
#   calibrate_exit4  a log with lost rows: exit 4 (model does not fit) kept, figures made
#   navigate       two navigate folders (X flipping, X locked; 300 s) and
#                  rins plot A --compare B (Fig 6)
#   consistency    rins consistency --plots at --noise-scale 1e6: exit 3 kept, figures made
#   allan | tune | observability   each command's --plots writes its figures
#   no_matplotlib  a python that cannot import matplotlib: one line, exit 0, the outputs intact
#   no_python      RINS_PYTHON names no program: one line, exit 0
#   installed      the binary in an install layout runs the script installed beside it
#   bad_folder     rins plot on a folder of no known kind: exit 2, one line
#   chromium       report.html of the calibrate case loads in headless Chromium without console
#                  errors; screenshot OUT/calibrate/report_screenshot.png (skip, 77, without chromium)
set -uo pipefail
rins=$1 out=$2 case=$3
here=$(cd "$(dirname "$0")" && pwd)
check() { /usr/bin/python3 "$here/check_report.py" "$@" || exit 1; }
fail() { echo "FAIL: $*" >&2; exit 1; }
run() {  # run EXPECTED_STATUS LOG rins-args...: the command's status must be EXPECTED_STATUS
  local want=$1 log=$2
  shift 2
  "$rins" "$@" >"$log" 2>&1
  local got=$?
  cat "$log"
  [[ $got == "$want" ]] || fail "rins $* exited $got, expected $want"
}
mkdir -p "$out"
cal_pngs=(states_dbeta.png states_lever_arms.png states_gyro_drift.png states_accel_bias.png velocity_error.png
  z_down_fluctuation.png flip_stages.png)
cal_table=(dbeta_ax dbeta_ay lever_y_y lever_y_z lever_z_y lever_z_z gyro_drift_x accel_bias_z)

case $case in
  calibrate)
    d=$out/calibrate
    rm -rf "$d" "$out/calibrate_noplots"
    run 0 "$out/calibrate.log" calibrate --duration-s 1300 --plots --out "$d"
    grep -q "^plots: ${#cal_pngs[@]} figures in " "$out/calibrate.log" || fail "no 'plots:' line"
    check "$d" "${cal_pngs[@]}" --table "${cal_table[@]}"
    for f in table.csv moves.csv summary.txt; do [[ -s $d/$f ]] || fail "calibrate wrote no $f"; done
    # plotting changes no numerical output: the same run without --plots writes the same files
    run 0 "$out/calibrate_noplots.log" calibrate --duration-s 1300 --out "$out/calibrate_noplots"
    for f in states.csv calibration.yaml smoothed_calibration.yaml nav_prior.csv nav_final.csv table.csv moves.csv; do
      cmp -s "$d/$f" "$out/calibrate_noplots/$f" || fail "$f differs with --plots"
    done
    ;;
  calibrate_exit4)
    # a log with lost rows (read with --max-interval-ratio 0): the model does not fit, exit 4, and
    # the figures are still made, the status kept
    d=$out/calibrate_exit4
    rm -rf "$d" "$out/sim_exit4"
    run 0 "$out/sim_exit4.log" simulate --duration-s 300 --out "$out/sim_exit4"
    awk 'NR == 1 || NR < 100 || (NR - 100) % 100 != 0 || ++n > 40' "$out/sim_exit4/imu.csv" >"$out/sim_exit4/dropped.csv"
    run 4 "$out/calibrate_exit4.log" calibrate --log "$out/sim_exit4/dropped.csv" --config \
      "$out/sim_exit4/scenario.resolved.yaml" --max-interval-ratio 0 --no-smooth --no-fit --out "$d" --plots
    grep -q "^model: does not fit" "$out/calibrate_exit4.log" || fail "no model verdict"
    check "$d" states_dbeta.png states_lever_arms.png states_gyro_drift.png states_accel_bias.png velocity_error.png \
      --table dbeta_ax accel_bias_z
    ;;
  navigate)
    for s in zhang2015 zhang2015-x-locked; do
      run 0 "$out/sim_$s.log" simulate --config config/$s.yaml --duration-s 300 --out "$out/sim_$s"
    done
    run 0 "$out/nav_a.log" navigate --log "$out/sim_zhang2015/imu.csv" --truth "$out/sim_zhang2015/truth.csv" \
      --out "$out/nav_flipping" --plots
    check "$out/nav_flipping" azimuth_error.png level_attitude_error.png velocity_error.png --table zhang2015
    run 0 "$out/nav_b.log" navigate --log "$out/sim_zhang2015-x-locked/imu.csv" \
      --truth "$out/sim_zhang2015-x-locked/truth.csv" --out "$out/nav_locked"
    run 0 "$out/plot_compare.log" plot "$out/nav_flipping" --compare "$out/nav_locked"
    check "$out/nav_flipping" azimuth_error.png level_attitude_error.png velocity_error.png \
      --table zhang2015 zhang2015-x-locked
    ;;
  consistency)
    run 3 "$out/consistency.log" consistency --runs 3 --duration-s 300 --noise-scale 1e6 --threads 2 \
      --out "$out/consistency" --plots
    check "$out/consistency" nees.png nis.png --table state attitude nis
    ;;
  allan)
    run 0 "$out/allan.log" allan --duration-s 300 --out "$out/allan" --plots
    check "$out/allan" allan.png --table gyro_x accel_z
    ;;
  tune)
    run 0 "$out/tune.log" tune --duration-s 200 --params zupt --max-evals 6 --no-hessian --out "$out/tune" --plots
    check "$out/tune" tune_trace.png --table zupt_sigma_mm_s
    ;;
  observability)
    run 0 "$out/observability.log" observability --duration-s 120 --out "$out/observability" --plots
    check "$out/observability" observability.png --table dbeta_ax lever_z_z
    ;;
  no_matplotlib)
    fake=$out/fake_site/matplotlib
    mkdir -p "$fake"
    echo 'raise ImportError("No module named matplotlib (hidden by the test)")' >"$fake/__init__.py"
    d=$out/no_matplotlib
    rm -rf "$d"
    PYTHONPATH=$out/fake_site run 0 "$out/no_matplotlib.log" calibrate --duration-s 60 --no-smooth --out "$d" --plots
    n=$(grep -c -e "--plots" -e "^plots:" "$out/no_matplotlib.log")
    [[ $n == 1 ]] || fail "expected one line about the plots, got $n"
    grep -Eq "^rins: calibrate --plots: no figures made: .*cannot import matplotlib.*python3-matplotlib.*outputs are written and unchanged$" \
      "$out/no_matplotlib.log" || fail "no clear message"
    grep -q "^calibration at t = 60.000 s" "$out/no_matplotlib.log" || fail "the table is not printed"
    for f in states.csv calibration.yaml nav_prior.csv nav_final.csv table.csv scenario.resolved.yaml; do
      [[ -s $d/$f ]] || fail "no $f"
    done
    [[ ! -e $d/report.html ]] || fail "a report without matplotlib"
    PYTHONPATH=$out/fake_site run 1 "$out/plot_no_matplotlib.log" plot "$d"
    ;;
  no_python)
    d=$out/no_python
    RINS_PYTHON=$out/no-such-python run 0 "$out/no_python.log" observability --duration-s 60 --out "$d" --plots
    grep -Eq "^rins: observability --plots: no figures made: cannot run .*no-such-python" "$out/no_python.log" ||
      fail "no clear message"
    [[ -s $d/observability.csv ]] || fail "no observability.csv"
    ;;
  installed)
    # the install layout (cmake --install: bin/rins, share/rins/rins_plot.py): the binary takes the
    # script beside it, not the source tree's (the copy says so)
    inst=$out/inst
    rm -rf "$inst" "$out/inst_obs"
    mkdir -p "$inst/bin" "$inst/share/rins"
    cp "$rins" "$inst/bin/rins"
    sed 's/^PROG = "rins plot"$/&\nprint("rins_plot.py: the installed copy", file=sys.stderr)/' \
      "$here/../../tools/plot/rins_plot.py" >"$inst/share/rins/rins_plot.py"
    grep -q "the installed copy" "$inst/share/rins/rins_plot.py" || fail "could not mark the installed copy"
    rins=$inst/bin/rins run 0 "$out/installed.log" observability --duration-s 60 --out "$out/inst_obs" --plots
    grep -q "^rins_plot.py: the installed copy" "$out/installed.log" || fail "the installed binary ran another script"
    check "$out/inst_obs" observability.png
    ;;
  bad_folder)
    mkdir -p "$out/empty"
    run 2 "$out/bad_folder.log" plot "$out/empty"
    grep -q "not an output folder rins plot knows" "$out/bad_folder.log" || fail "no clear message"
    run 2 "$out/bad_folder2.log" plot "$out/no-such-folder"
    ;;
  chromium)
    browser=$(command -v chromium || command -v chromium-browser) || { echo "SKIP: chromium not installed"; exit 77; }
    d=$out/calibrate
    [[ -s $d/report.html ]] || fail "no $d/report.html (the calibrate case makes it)"
    # as root Chromium needs --no-sandbox; a throw-away profile; console messages go to stderr as
    # INFO:CONSOLE lines (D-Bus errors of a machine without a session bus are not the page's)
    load() {  # load PAGE SCREENSHOT LOG
      local profile status
      profile=$(mktemp -d)
      timeout 120 "$browser" --headless --no-sandbox --disable-gpu --no-first-run --user-data-dir="$profile" \
        --enable-logging=stderr --v=0 --window-size=1300,2400 --screenshot="$2" "file://$(realpath "$1")" >"$3" 2>&1
      status=$?
      rm -rf "$profile"
      [[ $status == 0 ]] || { cat "$3"; fail "chromium exited $status on $1"; }
    }
    console_errors() { grep -E "CONSOLE|Uncaught|ERR_FILE_NOT_FOUND|Not allowed to load" "$1"; }
    # the check sees a console error: a page that makes one
    echo '<!DOCTYPE html><html><body><p>x</p><script>console.error("boom"); no_such_fn();</script></body></html>' \
      >"$out/console_error.html"
    load "$out/console_error.html" "$out/console_error.png" "$out/chromium_bad.log"
    console_errors "$out/chromium_bad.log" >/dev/null || fail "the console check misses the errors of a bad page"
    shot=$d/report_screenshot.png
    rm -f "$shot"
    load "$d/report.html" "$shot" "$out/chromium.log"
    if console_errors "$out/chromium.log"; then
      fail "console errors while loading report.html"
    fi
    check_shot() { /usr/bin/python3 - "$1" <<'PY'
import struct, sys
d = open(sys.argv[1], "rb").read()
assert d[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
w, h = struct.unpack(">II", d[16:24])
assert w >= 1000 and h >= 1000 and len(d) > 50_000, (w, h, len(d))
print(f"ok  screenshot {sys.argv[1]}: {w} x {h} px, {len(d)} bytes")
PY
    }
    check_shot "$shot" || fail "bad screenshot"
    ;;
  *) fail "unknown case $case" ;;
esac
echo "ok  $case"
