#!/usr/bin/env bash
# check_log_formats.sh RINS OUT: `rins convert` and --log-format on the command line: a short
# simulated log converted to rins-bin and back is byte-identical; navigate reads the binary log
# with the same result; bad input in every new format exits 2 naming file:line or file:offset.
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
out=$dir
rm -rf "$out" && mkdir -p "$out"
expect 0 "simulated 200 samples" simulate --duration-s 10 --out "$out/sim"
expect 0 "converted 201 rows .* from rins-csv to rins-bin" convert --log "$out/sim/imu.csv" --out-format rins-bin --out "$out/imu.rbin"
expect 0 "converted 201 rows .* from rins-bin to rins-csv" convert --log "$out/imu.rbin" --log-format rins-bin --out-format rins-csv --out "$out/back.csv"
cmp "$out/sim/imu.csv" "$out/back.csv" || fail "CSV -> rins-bin -> CSV is not byte-identical"
expect 0 "navigated 201 rows" navigate --log "$out/sim/imu.csv" --config "$out/sim/scenario.resolved.yaml" --out "$out/nav_csv"
expect 0 "navigated 201 rows" navigate --log "$out/imu.rbin" --log-format rins-bin --config "$out/sim/scenario.resolved.yaml" --out "$out/nav_bin"
cmp "$out/nav_csv/nav.csv" "$out/nav_bin/nav.csv" || fail "navigate of rins-bin differs from rins-csv"
# --nav-rate-hz: the rows of the 2 Hz grid (and the last), each the row of the full file of its time
expect 0 "nav.csv \(21 rows: --nav-rate-hz 2\)" navigate --log "$out/imu.rbin" --log-format rins-bin --config "$out/sim/scenario.resolved.yaml" --nav-rate-hz 2 --out "$out/nav_2hz"
[[ $(wc -l <"$out/nav_2hz/nav.csv") -eq 22 ]] || fail "nav.csv at 2 Hz: $(wc -l <"$out/nav_2hz/nav.csv") lines, expected 22"
[[ -z $(grep -vxFf "$out/nav_bin/nav.csv" "$out/nav_2hz/nav.csv") ]] || fail "nav.csv at 2 Hz has rows that are not the full file's"
[[ $(tail -1 "$out/nav_2hz/nav.csv") == $(tail -1 "$out/nav_bin/nav.csv") ]] || fail "nav.csv at 2 Hz does not end with the last sample"
expect 2 "nav-rate-hz" navigate --log "$out/imu.rbin" --log-format rins-bin --nav-rate-hz -1 --out "$out/nav_bad"
# bad binary input: magic, version, checksum, truncation
python3 - "$out" <<'PY'
import sys
d = sys.argv[1]
b = bytearray(open(d + "/imu.rbin", "rb").read())
h = int.from_bytes(b[12:16], "little")
def put(name, data): open(d + "/" + name, "wb").write(bytes(data))
x = bytearray(b); x[0:1] = b"X"; put("magic.rbin", x)
x = bytearray(b); x[8] = 7; put("version.rbin", x)
x = bytearray(b); x[h + 4 + 100] ^= 1; put("crc.rbin", x)
put("cut.rbin", b[: h + 4 + 72 * 10 + 3])
open(d + "/short.kfgins", "w").write("1.00 0 0 0 0 0 -0.049\n1.005 0 0 0 0 0 -0.049\n1.010 0 0 0 0 -0.049\n")
open(d + "/turning.csv", "w").write("t,dtheta_x,dtheta_y,dtheta_z,dvel_x,dvel_y,dvel_z,enc_x,enc_z\n"
                                   "0,0,0,0,0,0,0.49,0,0\n0.05,0,0,0,0,0,0.49,0,0.01\n")
open(d + "/bad_log.yaml", "w").write(open(d + "/sim/scenario.resolved.yaml").read().replace("  kind: increments", "  kind: increment"))
PY
# a turning IMU cannot become kf-gins (a fixed IMU); a failed conversion leaves no output
expect 2 "kf-gins is for a fixed IMU: row 2" convert --log "$out/turning.csv" --out-format kf-gins --out "$out/imu.kfgins"
[[ ! -e $out/imu.kfgins && ! -e $out/imu.kfgins.tmp ]] || fail "a failed conversion left its output"
expect 2 "is a directory" convert --log "$out/sim/imu.csv" --out "$out/sim"
expect 2 "does not exist" convert --log "$out/sim/imu.csv" --out "$out/no/such/x.rbin"
expect 2 "magic.rbin:offset 0: not a rins-bin log: bad magic" navigate --log "$out/magic.rbin" --log-format rins-bin --out "$out/n1"
expect 2 "version.rbin:offset 8: format version 7 is not supported" navigate --log "$out/version.rbin" --log-format rins-bin --out "$out/n2"
expect 2 "crc.rbin:offset [0-9]+: block checksum mismatch" calibrate --log "$out/crc.rbin" --log-format rins-bin --no-smooth --no-fit --out "$out/n3"
expect 2 "cut.rbin:offset [0-9]+: truncated record" navigate --log "$out/cut.rbin" --log-format rins-bin --out "$out/n4"
expect 2 "short.kfgins:3: expected 7 fields" navigate --log "$out/short.kfgins" --log-format kf-gins --out "$out/n5"
expect 2 "bad_log.yaml:[0-9]+: log.kind: must be one of: increments, rates" navigate --log "$out/sim/imu.csv" --log-format csv-map --config "$out/bad_log.yaml" --out "$out/n6"
expect 2 "--log-format: .*bogus" navigate --log "$out/sim/imu.csv" --log-format bogus --out "$out/n7"
echo "ok"
