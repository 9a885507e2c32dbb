#!/usr/bin/env python3
"""Mutation harness of the `rins` command line (issue 13, test 3: no silent garbage).

Regenerates, from a fixed seed, mutations of a 60 s version of config/zhang2015.yaml and of a
60 s simulated log, runs the commands over them (two worker processes at a time) and checks
every run:

  - no signal, no crash, no hang: the exit status is one of 0..4 (tools/exit_codes.hpp);
  - a run that exits 0 (or 3, 4: a result was written) prints and writes no non-finite number:
    no `nan`/`inf`/`infinity` token (any case, any sign) in stdout, stderr or any file of its
    output folder;
  - a run that exits 1 or 2 says why on stderr (`rins: error: <message>`) and leaves nothing in
    its (new) output folder, but for `calibrate`'s degraded result (an offline stage failed:
    the online files are committed, `rins: smoother failed: <why>`).

Scenario mutations (default 988): every number of the scenario replaced by 1e308, -1e308, nan,
0, -1 and 1e-308; every line deleted and every line duplicated; the rest drawn from further
replacements (a string, .inf, 1e30, ...) and probe-like edits (truncation, swapped lines, a tab,
a key typo, a removed value, a stray character). Each goes through `rins simulate`; one that
loads (exit 0) also through a second command in rotation (calibrate --no-smooth --no-fit, run,
calibrate --no-fit, fit, smooth, allan, consistency, tune, observability), on a shortened run
where the command is slow.

Log mutations (default 1200) of a simulated 60 s log (and of its truth): delete, duplicate or
swap rows; a field made huge, tiny, negative, nan, inf or text; flipped bytes; shifted, offset
or rescaled times; encoder jumps; sustained rates and forces just inside the reader's
plausibility limits; header, line-ending and truncation edits; an eighth of them mutate the truth
file instead. Each goes through `navigate` or `calibrate --no-smooth --no-fit` in turn; one that
is accepted (exit 0) also through the other, and a tenth of those through `smooth` or `fit`.
Every other mutation is also applied to a static 60 s log and goes through `allan`.

Prints a summary (runs per command and exit status) and, for every failed check, the mutation
and the command that reproduces it (the mutated input is kept under --work). Exit status 0 when
every check passed, 1 otherwise. Python 3 standard library only.

  mutate_cli.py --rins build/tools/rins [--source .] [--work DIR] [--seed N] [--jobs 2]
                [--scenarios N] [--logs N]
"""

import argparse
import concurrent.futures
import math
import os
import random
import re
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time

# A non-finite number as printed by C++ (nan, -nan, inf, -inf, nan(0x...)), Python or YAML
# (.nan, .inf): the token must stand alone (not part of a word or of a path component).
NON_FINITE = re.compile(r"(?<![A-Za-z0-9_./\\])[-+]?\.?(?:nan|inf|infinity)(?![A-Za-z0-9_/\\])", re.IGNORECASE)

TIMEOUT_S = 45  # per run; the mutated inputs are 60 s runs, each command takes a second or less
FILE_LIMIT_BYTES = 256 << 20  # per file (RLIMIT_FSIZE): a 60 s run writes a few MB
MEMORY_LIMIT_BYTES = 3 << 30  # RLIMIT_AS

# Runs the harness cannot judge: none. (Before the scenario bounds, run.duration_s: 1e308 simulated
# for ever; it is now refused at load time.)
EXPECTED = []


def expected(run):
    return bool(run.problems) and all(
        any(m.search(run.mutation) and p.search(problem) for m, p in EXPECTED) for problem in run.problems)


# ---- the runs ------------------------------------------------------------------------------


class Run:
    """One command over one mutated input, and what the checks found."""

    def __init__(self, kind, index, mutation, command, args, out):
        self.kind, self.index, self.mutation, self.command = kind, index, mutation, command
        self.args, self.out = args, out
        self.code = None
        self.problems = []
        self.wall_s = 0.0
        self.stderr_tail = ""
        self.leads = False  # on exit 0, the runs that follow it (plan) start


def limits():
    """Limits of this process, inherited by every run: file size, memory, no core files."""
    resource.setrlimit(resource.RLIMIT_FSIZE, (FILE_LIMIT_BYTES, FILE_LIMIT_BYTES))
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def non_finite_in(text):
    m = NON_FINITE.search(text)
    if not m:
        return None
    line_start = text.rfind("\n", 0, m.start()) + 1
    line_end = text.find("\n", m.end())
    line_no = text.count("\n", 0, m.start()) + 1
    return "line %d: %r" % (line_no, text[line_start : line_end if line_end >= 0 else len(text)][:200])


def check(run, done):
    """Fills run.problems from a finished process."""
    code = done.returncode
    run.code = code
    stdout = done.stdout.decode("utf-8", "replace")
    stderr = done.stderr.decode("utf-8", "replace")
    run.stderr_tail = stderr.strip().splitlines()[-1][:300] if stderr.strip() else ""
    if code < 0:
        name = signal.Signals(-code).name if -code in signal.Signals.__members__.values() else str(-code)
        run.problems.append("killed by signal %s" % name)
        return
    if code > 4:
        run.problems.append("exit status %d is not one of 0..4" % code)
        return
    # (rins calibrate degrades when an offline stage fails: "rins: smoother failed: <why>; ...")
    if code in (1, 2) and not re.search(r"^rins: (error: \S|(smoother|paper fit) failed: \S)", stderr, re.MULTILINE):
        run.problems.append("exit %d without 'rins: error: <why>' on stderr" % code)
    degraded = re.search(r"^rins: (smoother|paper fit) failed: ", stderr, re.MULTILINE)
    if code in (1, 2) and not degraded and os.path.isdir(run.out):  # a failed run commits nothing
        left = [e for e in os.listdir(run.out) if e != ".rins.lock"]
        if left:
            run.problems.append("exit %d left files in its new output folder: %s" % (code, ", ".join(sorted(left))))
    if code in (0, 3, 4):
        for name, text in (("stdout", stdout), ("stderr", stderr)):
            where = non_finite_in(text)
            if where:
                run.problems.append("exit %d with a non-finite number in %s, %s" % (code, name, where))
        if os.path.isdir(run.out):
            for entry in sorted(os.listdir(run.out)):
                path = os.path.join(run.out, entry)
                if entry == ".rins.lock" or not os.path.isfile(path):
                    continue
                with open(path, "rb") as f:
                    where = non_finite_in(f.read().decode("utf-8", "replace"))
                if where:
                    run.problems.append("exit %d with a non-finite number in %s, %s" % (code, entry, where))


def execute(run, rins, cwd):
    start = time.monotonic()
    try:
        done = subprocess.run([rins] + run.args, cwd=cwd, capture_output=True, timeout=TIMEOUT_S)
        check(run, done)
    except subprocess.TimeoutExpired:
        run.code = "timeout"
        run.problems.append("no answer within %d s (killed)" % TIMEOUT_S)
    run.wall_s = time.monotonic() - start
    if not run.problems:
        shutil.rmtree(run.out, ignore_errors=True)
    return run


# ---- scenario mutations --------------------------------------------------------------------

NUMBER = re.compile(r"(?<![A-Za-z0-9_.])-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![A-Za-z0-9_.])")
REQUIRED_SCENARIO_VALUES = ["1e308", "-1e308", "nan", "0", "-1", "1e-308"]
OTHER_SCENARIO_VALUES = ["abc", ".inf", "-.inf", ".nan", "1e30", "1e6", "-1e6", "5e-324", "'1'", "[1, 2, 3]",
                         "{a: 1}", "", "1e309", "0x10", "1_000", "~", "true", "2.5"]


def base_scenario(source):
    with open(os.path.join(source, "config", "zhang2015.yaml")) as f:
        text = f.read()
    shortened = text.replace("duration_s: 3600", "duration_s: 60", 1)
    if shortened == text:
        raise SystemExit("mutate_cli: config/zhang2015.yaml has no 'duration_s: 3600' to shorten")
    return shortened


def number_sites(lines):
    """(line index, start, end) of every number outside comments and the description."""
    sites = []
    in_description = False
    for i, line in enumerate(lines):
        if line.startswith("description:"):
            in_description = True
            continue
        if in_description:
            if line.startswith(" ") or not line.strip():
                continue
            in_description = False
        code = line.split("#", 1)[0]
        for m in NUMBER.finditer(code):
            sites.append((i, m.start(), m.end()))
    return sites


def scenario_mutations(base, count, rng):
    """`count` (description, text) pairs, in a fixed order for a given seed."""
    lines = base.split("\n")
    sites = number_sites(lines)

    def replace(site, value):
        i, a, b = site
        new = list(lines)
        old = new[i][a:b]
        new[i] = new[i][:a] + value + new[i][b:]
        return "line %d: %s -> %s  (%s)" % (i + 1, old, value or "(empty)", lines[i].strip()), "\n".join(new)

    def delete(i):
        return "line %d deleted  (%s)" % (i + 1, lines[i].strip()), "\n".join(lines[:i] + lines[i + 1 :])

    def duplicate(i):
        return "line %d duplicated  (%s)" % (i + 1, lines[i].strip()), "\n".join(lines[: i + 1] + lines[i:])

    required = [replace(s, v) for s in sites for v in REQUIRED_SCENARIO_VALUES]
    code_lines = [i for i, line in enumerate(lines) if line.strip()]
    required += [delete(i) for i in code_lines] + [duplicate(i) for i in code_lines]

    def probe(r):
        kind = r.randrange(8)
        if kind == 0:
            cut = r.randrange(len(base))
            return "truncated at byte %d" % cut, base[:cut]
        if kind == 1:
            i = r.randrange(len(lines) - 1)
            new = list(lines)
            new[i], new[i + 1] = new[i + 1], new[i]
            return "lines %d and %d swapped" % (i + 1, i + 2), "\n".join(new)
        if kind == 2:
            i = r.choice(code_lines)
            new = list(lines)
            new[i] = "\t" + new[i]
            return "line %d indented with a tab" % (i + 1), "\n".join(new)
        if kind == 3:
            i = r.choice(code_lines)
            new = list(lines)
            key = re.match(r"(\s*-?\s*)([A-Za-z_]+)", new[i])
            if not key:
                return delete(i)
            a, b = key.span(2)
            new[i] = new[i][:a] + new[i][a:b][::-1] + new[i][b:]
            return "line %d: key %s reversed" % (i + 1, new[i][a:b]), "\n".join(new)
        if kind == 4:
            i = r.choice(code_lines)
            new = list(lines)
            new[i] = new[i].split(":", 1)[0] + ":"
            return "line %d: value removed  (%s)" % (i + 1, lines[i].strip()), "\n".join(new)
        if kind == 5:
            pos = r.randrange(len(base))
            ch = r.choice(["\0", "\xff", ":", "-", "[", "{", "'", '"', "#", "&", "*", "!", "%", "|", ">"])
            return "byte %d replaced by %r" % (pos, ch), base[:pos] + ch + base[pos + 1 :]
        if kind == 6:
            site = r.choice(sites)
            i, a, b = site
            old = float(lines[i][a:b])
            value = repr(old * r.choice([1e3, 1e6, -1.0, 1e-6, 1e100]))
            return replace(site, value)
        site = r.choice(sites)
        return replace(site, r.choice(OTHER_SCENARIO_VALUES))

    others = [replace(s, v) for s in sites for v in OTHER_SCENARIO_VALUES]
    rng.shuffle(others)
    extra = max(0, count - len(required))
    pool = others[: extra - extra // 3] + [probe(rng) for _ in range(extra // 3)]
    chosen = (required + pool)[:count]
    while len(chosen) < count:
        chosen.append(probe(rng))
    return chosen


# The second command of a scenario mutation that loads, in rotation: (name, args after the command).
SECOND_COMMANDS = [
    ("calibrate", ["--no-smooth", "--no-fit"]),
    ("run", []),
    ("calibrate", ["--no-smooth", "--no-fit"]),
    ("calibrate", ["--no-fit", "--duration-s", "20"]),
    ("fit", []),
    ("smooth", ["--iterations", "1", "--duration-s", "20"]),
    ("calibrate", ["--no-smooth", "--no-fit"]),
    ("allan", []),
    ("consistency", ["--runs", "2", "--duration-s", "20", "--skip-s", "5", "--threads", "1"]),
    ("tune", ["--duration-s", "20", "--max-evals", "4", "--params", "arw", "--no-hessian", "--threads", "1"]),
    ("observability", ["--duration-s", "20"]),
]


# ---- log mutations -------------------------------------------------------------------------

FIELD_VALUES = ["1e308", "-1e308", "1e300", "1e30", "1e10", "1e-308", "5e-324", "-1", "0", "nan", "-nan", "inf",
                "-inf", "abc", "", "0x1p3", "1e", "+", "--1", " 1 ", "1,2", "1e-5", "3.14159", "1.7976931348623157e308",
                "NaN", "Infinity", "1e400", "-0", "1d3"]


def parse_rows(text):
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def join(lines):
    return "\n".join(lines) + "\n"


def fields(line):
    return line.split(",")


def log_mutation(kind, lines, rng, static=False):
    """A mutation of the log `lines` (header first): (description, text)."""
    header, rows = lines[0], lines[1:]
    n = len(rows)
    ncol = len(fields(header))
    dt = float(fields(rows[1])[0]) - float(fields(rows[0])[0])
    out = list(lines)

    def row_index(low=0):
        return rng.randrange(low, n)

    def set_field(r, c, value):
        f = fields(out[1 + r])
        f[c] = value
        out[1 + r] = ",".join(f)

    def get(r, c):
        return float(fields(out[1 + r])[c])

    if kind == "delete_row":
        r = row_index()
        del out[1 + r]
        return "row %d deleted" % (r + 1), join(out)
    if kind == "duplicate_row":
        r = row_index()
        out.insert(1 + r, out[1 + r])
        return "row %d duplicated" % (r + 1), join(out)
    if kind == "swap_rows":
        r = row_index() if n > 1 else 0
        r = min(r, n - 2)
        out[1 + r], out[2 + r] = out[2 + r], out[1 + r]
        return "rows %d and %d swapped" % (r + 1, r + 2), join(out)
    if kind == "field":
        r, c, v = row_index(), rng.randrange(ncol), rng.choice(FIELD_VALUES)
        set_field(r, c, v)
        return "row %d, column %s = %r" % (r + 1, fields(header)[c], v), join(out)
    if kind == "field_scale":
        r, c = row_index(1), rng.randrange(1, ncol)
        k = rng.choice([-1.0, 0.0, 1e3, 1e6, 1e-6, 2.0, 100.0])
        set_field(r, c, repr(get(r, c) * k))
        return "row %d, column %s times %g" % (r + 1, fields(header)[c], k), join(out)
    if kind == "byte":
        text = join(out)
        pos = rng.randrange(len(text))
        ch = rng.choice(["\0", "\xff", ",", ".", "-", "e", "\n", "\r", " ", "9", "x", "+", "\t"])
        return "byte %d replaced by %r" % (pos, ch), text[:pos] + ch + text[pos + 1 :]
    if kind == "bytes":
        text = list(join(out))
        k = rng.choice([2, 5, 20])
        for _ in range(k):
            text[rng.randrange(len(text))] = rng.choice("0123456789.-e,")
        return "%d bytes replaced by number characters" % k, "".join(text)
    if kind == "time_shift":
        r = row_index()
        delta = rng.choice([0.3 * dt, -0.3 * dt, 0.45 * dt, -0.45 * dt, 1.4 * dt, 10.0, -10.0, 1e-12, -dt])
        set_field(r, 0, repr(get(r, 0) + delta))
        return "row %d: t %+g s" % (r + 1, delta), join(out)
    if kind == "time_offset":
        offset = rng.choice([1e9, 1e12, 1e15, -1e3, 1e300, -1e308])
        for r in range(n):
            set_field(r, 0, repr(get(r, 0) + offset))
        return "every t %+g s" % offset, join(out)
    if kind == "time_scale":
        k = rng.choice([1e-3, 1e-6, 1e-9, 10.0, 1e3, -1.0, 1e-300])
        for r in range(n):
            set_field(r, 0, repr(get(r, 0) * k))
        return "every t times %g" % k, join(out)
    if kind == "time_and_increments_scale":  # a consistent log at another rate: same rates and forces
        k = rng.choice([1e-3, 1e-6, 1e3, 1e-9])
        for r in range(n):
            for c in range(0, 7):
                set_field(r, c, repr(get(r, c) * k))
        return "every t and increment times %g" % k, join(out)
    if kind == "encoder_jump":
        r, c = row_index(1), rng.choice([7, 8])
        delta = rng.choice([math.pi / 2, -math.pi / 2, 2 * math.pi, -2 * math.pi, math.pi, 1e6, 1e300, 0.05, 1e-3])
        set_field(r, c, repr(get(r, c) + delta))
        return "row %d, %s %+g rad" % (r + 1, fields(header)[c], delta), join(out)
    if kind == "encoder_step_all":
        c = rng.choice([7, 8])
        delta = rng.choice([2 * math.pi, 1e6, 1e15, -4 * math.pi])
        r0 = row_index(1)
        for r in range(r0, n):
            set_field(r, c, repr(get(r, c) + delta))
        return "rows %d.. %s %+g rad" % (r0 + 1, fields(header)[c], delta), join(out)
    if kind == "sustained":  # extreme rates or forces that the reader's plausibility limits still accept
        c = rng.randrange(1, 7)
        r0 = row_index(1)
        length = rng.choice([1, 10, 100, n])
        limit = (999.0 * math.pi / 180.0) if c <= 3 else 49.0 * 9.80665
        sign = rng.choice([1.0, -1.0])
        for r in range(r0, min(n, r0 + length)):
            set_field(r, c, repr(sign * limit * dt))
        return "rows %d..%d: %s at %s of its plausibility limit" % (r0 + 1, min(n, r0 + length), fields(header)[c],
                                                                    "99.9 %" if c <= 3 else "98 %"), join(out)
    if kind == "encoder_spin":  # an encoder turning at 999 deg/s from a row on
        c = rng.choice([7, 8])
        r0 = row_index(1)
        step = 999.0 * math.pi / 180.0 * dt
        base = get(r0, c)
        for r in range(r0, n):
            set_field(r, c, repr(base + (r - r0) * step))
        return "rows %d..: %s turning at 999 deg/s" % (r0 + 1, fields(header)[c]), join(out)
    if kind == "truncate":
        text = join(out)
        cut = rng.randrange(len(text))
        return "truncated at byte %d" % cut, text[:cut]
    if kind == "short":
        keep = rng.choice([0, 1, 2, 3])
        return "only the header and %d rows" % keep, join(out[: 1 + keep])
    if kind == "header":
        h = fields(header)
        choice = rng.randrange(6)
        if choice == 0:
            return "header deleted", join(out[1:])
        if choice == 1:
            h[rng.randrange(ncol)] = h[rng.randrange(ncol)]
            out[0] = ",".join(h)
            return "header: %s" % out[0], join(out)
        if choice == 2:
            out[0] = header + ",temp_c"
            return "header: an extra column without values", join(out)
        if choice == 3:
            out[0] = header + ",temp_c"
            v = rng.choice(["20", "1e308", "-1e308", "5e-324"])
            for r in range(n):
                out[1 + r] += "," + v
            return "an extra column temp_c = %s" % v, join(out)
        if choice == 4:
            out.insert(1, header)
            return "header repeated", join(out)
        return "header upper case", join([header.upper()] + out[1:])
    if kind == "format":
        choice = rng.randrange(4)
        if choice == 0:
            return "CRLF line ends", "\r\n".join(out) + "\r\n"
        if choice == 1:
            return "UTF-8 byte order mark", "\ufeff" + join(out)
        if choice == 2:
            r = row_index(1)
            out.insert(1 + r, "")
            return "blank line before row %d" % (r + 1), join(out)
        return "no newline at the end", "\n".join(out)
    raise ValueError(kind)


LOG_KINDS = [("field", 30), ("field_scale", 8), ("byte", 8), ("bytes", 4), ("delete_row", 4), ("duplicate_row", 3),
             ("swap_rows", 3), ("time_shift", 6), ("time_offset", 3), ("time_scale", 3),
             ("time_and_increments_scale", 3), ("encoder_jump", 6), ("encoder_step_all", 3), ("sustained", 8),
             ("encoder_spin", 3), ("truncate", 3), ("short", 2), ("header", 3), ("format", 2)]

TRUTH_VALUES = ["0", "1e308", "-1e308", "1e300", "1e-308", "-1", "1e10", "100", "-90.5", "720"]


def truth_mutation(lines, rng):
    header, rows = lines[0], lines[1:]
    names = fields(header)
    out = list(lines)
    choice = rng.randrange(3)
    r = rng.randrange(len(rows))
    if choice == 0:  # a zero or huge quaternion
        v = rng.choice(["0", "1e300", "1e-300", "-1"])
        f = fields(out[1 + r])
        f[1:5] = [v] * 4
        out[1 + r] = ",".join(f)
        return "truth row %d: q = (%s, %s, %s, %s)" % (r + 1, v, v, v, v), join(out)
    c = rng.randrange(1, len(names))
    v = rng.choice(TRUTH_VALUES)
    if choice == 1:
        f = fields(out[1 + r])
        f[c] = v
        out[1 + r] = ",".join(f)
        return "truth row %d, column %s = %s" % (r + 1, names[c], v), join(out)
    for k in range(len(rows)):
        f = fields(out[1 + k])
        f[c] = v
        out[1 + k] = ",".join(f)
    return "every truth row: %s = %s" % (names[c], v), join(out)


# ---- driver --------------------------------------------------------------------------------


def write(path, text):
    with open(path, "w", encoding="utf-8", errors="surrogateescape", newline="") as f:
        f.write(text)


def simulate_base(rins, source, work, name, scenario_text):
    d = os.path.join(work, name)
    os.makedirs(d, exist_ok=True)
    config = os.path.join(d, "scenario.yaml")
    write(config, scenario_text)
    out = os.path.join(d, "sim")
    done = subprocess.run([rins, "simulate", "--config", config, "--out", out], cwd=source, capture_output=True)
    if done.returncode != 0:
        raise SystemExit("mutate_cli: simulating the base log failed:\n" + done.stderr.decode())
    with open(os.path.join(out, "imu.csv")) as f:
        imu = parse_rows(f.read())
    with open(os.path.join(out, "truth.csv")) as f:
        truth = parse_rows(f.read())
    return config, imu, truth


def static_scenario(text):
    """The base scenario with the gimbals at rest (for allan)."""
    start = text.index("  segments:")
    end = text.index("\ntruth:")
    return text[:start] + "  segments: []\n" + text[end:]


def plan(args, rins, source, work):
    rng = random.Random(args.seed)
    base = base_scenario(source)
    runs = []
    # scenario mutations
    sdir = os.path.join(work, "scenarios")
    os.makedirs(sdir, exist_ok=True)
    second = []
    for i, (what, text) in enumerate(scenario_mutations(base, args.scenarios, rng)):
        path = os.path.join(sdir, "%04d.yaml" % i)
        write(path, text)
        out = os.path.join(sdir, "%04d.out" % i)
        runs.append(Run("scenario", i, what, "simulate", ["simulate", "--config", path, "--out", out], out))
        runs[-1].leads = True
        name, extra = SECOND_COMMANDS[i % len(SECOND_COMMANDS)]
        out2 = os.path.join(sdir, "%04d.%s" % (i, name))
        second.append(Run("scenario", i, what, name, [name, "--config", path] + extra + ["--out", out2], out2))
    # log mutations: a primary command in rotation; one that accepts the log (exit 0) is followed
    # by the other commands over the same log
    config, imu, truth = simulate_base(rins, source, work, "base_rotating", base)
    _, static_imu, _ = simulate_base(rins, source, work, "base_static", static_scenario(base))
    ldir = os.path.join(work, "logs")
    os.makedirs(ldir, exist_ok=True)
    kinds = [k for k, w in LOG_KINDS for _ in range(w)]
    truth_path = os.path.join(work, "base_rotating", "sim", "truth.csv")
    good_log = os.path.join(work, "base_rotating", "sim", "imu.csv")

    def log_run(i, what, name, args):
        out = os.path.join(ldir, "%04d.%s" % (i, name))
        return Run("log", i, what, name, [name] + args + ["--out", out], out)

    for i in range(args.logs):
        seed = rng.randrange(1 << 30)
        if i % 8 == 7:  # a mutated truth beside the good log
            what, ttext = truth_mutation(truth, random.Random(seed))
            tpath = os.path.join(ldir, "%04d.truth.csv" % i)
            write(tpath, ttext)
            t_args = ["--log", good_log, "--truth", tpath, "--config", config]
            runs.append(log_run(i, what, "navigate", t_args))
            runs[-1].leads = True
            second.append(log_run(i, what, "calibrate", t_args + ["--no-smooth", "--no-fit"]))
            continue
        kind = kinds[random.Random(seed).randrange(len(kinds))]
        what, text = log_mutation(kind, imu, random.Random(seed))
        lpath = os.path.join(ldir, "%04d.csv" % i)
        write(lpath, text)
        truth_args = ["--truth", truth_path] if i % 4 == 1 and kind in ("field", "sustained", "encoder_jump") else []
        nav = log_run(i, what, "navigate", ["--log", lpath] + truth_args + ["--config", config])
        cal = log_run(i, what, "calibrate", ["--log", lpath] + truth_args + ["--config", config, "--no-smooth", "--no-fit"])
        primary, other = (nav, cal) if i % 2 == 0 else (cal, nav)
        primary.leads = True
        runs.append(primary)
        second.append(other)
        if i % 10 == 3:
            second.append(log_run(i, what, "smooth", ["--log", lpath, "--config", config, "--iterations", "1"]))
        if i % 10 == 8:
            second.append(log_run(i, what, "fit", ["--log", lpath, "--config", config]))
        if i % 2 == 1:  # allan, on the same mutation of a static log
            what_static, text_static = log_mutation(kind, static_imu, random.Random(seed))
            spath = os.path.join(ldir, "%04d.static.csv" % i)
            write(spath, text_static)
            runs.append(log_run(i, what_static, "allan", ["--log", spath]))
    return runs, second


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rins", required=True, help="the rins binary")
    p.add_argument("--source", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."),
                   help="the source tree (config/zhang2015.yaml; the working directory of the runs)")
    p.add_argument("--work", default=None, help="work directory (default: a fresh one under /tmp)")
    p.add_argument("--seed", type=int, default=13)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--scenarios", type=int, default=988)
    p.add_argument("--logs", type=int, default=1200)
    p.add_argument("--list-exit", type=int, action="append", default=[],
                   help="also list every run that exited with this status, with its mutation and message (repeatable)")
    args = p.parse_args()
    rins = os.path.abspath(args.rins)
    source = os.path.abspath(args.source)
    work = os.path.abspath(args.work or os.path.join("/tmp", "rins_mutate_%d" % os.getpid()))
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    start = time.monotonic()
    runs, second = plan(args, rins, source, work)
    limits()  # inherited by every run (set after the base logs are simulated)
    print("mutate_cli: %d scenario mutations, %d log mutations (seed %d), %d workers; work in %s"
          % (args.scenarios, args.logs, args.seed, args.jobs, work), flush=True)

    lock = threading.Lock()
    finished = []
    followers = {}
    for r in second:
        followers.setdefault((r.kind, r.index), []).append(r)

    def progress(r):
        with lock:
            finished.append(r)
            if len(finished) % 500 == 0:
                print("  %d runs, %.0f s" % (len(finished), time.monotonic() - start), flush=True)

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        pending = set()

        def submit(r):
            f = pool.submit(execute, r, rins, source)
            f.run = r
            pending.add(f)

        for r in runs:
            submit(r)
        # a first run that accepted its input (exit 0) is followed by the other commands over it
        while pending:
            done, _ = concurrent.futures.wait(pending, return_when=concurrent.futures.FIRST_COMPLETED)
            for f in done:
                pending.discard(f)
                r = f.result()
                progress(r)
                if r.leads and r.code == 0:
                    for follower in followers.get((r.kind, r.index), []):
                        submit(follower)
    wall = time.monotonic() - start
    by_command = {}
    for r in finished:
        key = (r.kind, r.command)
        by_command.setdefault(key, {})
        by_command[key][r.code] = by_command[key].get(r.code, 0) + 1
    codes = sorted({c for d in by_command.values() for c in d}, key=str)
    print("\nruns by input, command and exit status:")
    print("  %-10s %-14s %6s  %s" % ("input", "command", "runs", "  ".join("%6s" % ("exit %s" % c) for c in codes)))
    for (kind, command), d in sorted(by_command.items()):
        print("  %-10s %-14s %6d  %s" % (kind, command, sum(d.values()),
                                         "  ".join("%6d" % d.get(c, 0) for c in codes)))
    totals = {}
    for r in finished:
        totals[r.code] = totals.get(r.code, 0) + 1
    print("  %-25s %6d  %s" % ("all", len(finished), "  ".join("%6d" % totals.get(c, 0) for c in codes)))
    # what the numerical failures (exit 1) said, numbers and paths blanked
    said = {}
    for r in finished:
        if r.code == 1:
            key = re.sub(r"-?\d[\d.e+-]*", "N", re.sub(r"(?<![\w])/[\w./-]+", "<path>", r.stderr_tail))[:160]
            said.setdefault(key, []).append(r)
    if said:
        print("\nexit 1 messages (numbers as N):")
        for key, rs in sorted(said.items(), key=lambda kv: -len(kv[1])):
            print("  %4d x %s\n         e.g. %s mutation %d (%s), rins %s:\n         %s"
                  % (len(rs), key, rs[0].kind, rs[0].index, rs[0].mutation, rs[0].command, rs[0].stderr_tail))
    for code in args.list_exit:
        listed = sorted((r for r in finished if r.code == code), key=lambda r: (r.kind, r.index, r.command))
        print("\nruns with exit %d (%d):" % (code, len(listed)))
        for r in listed:
            print("  %s mutation %d (%s), rins %s: %s" % (r.kind, r.index, r.mutation, r.command, r.stderr_tail))
    failures = [r for r in finished if r.problems and not expected(r)]
    known = [r for r in finished if expected(r)]
    print("\n%d runs in %.1f s wall time (%d workers); %d failed checks, %d expected"
          % (len(finished), wall, args.jobs, len(failures), len(known)))
    for r in sorted(known, key=lambda r: (r.kind, r.index, r.command)):
        print("  expected: %s mutation %d (%s), rins %s: %s" % (r.kind, r.index, r.mutation, r.command,
                                                               "; ".join(r.problems)))
    for r in sorted(failures, key=lambda r: (r.kind, r.index, r.command)):
        print("\nFAIL %s mutation %d (%s), rins %s: exit %s" % (r.kind, r.index, r.mutation, r.command, r.code))
        for problem in r.problems:
            print("  " + problem)
        if r.stderr_tail:
            print("  stderr: " + r.stderr_tail)
        print("  reproduce: (cd %s && %s %s)" % (shlex.quote(source), shlex.quote(rins),
                                                   " ".join(shlex.quote(a) for a in r.args)))
    if not failures:
        shutil.rmtree(work, ignore_errors=True)
        print("mutate_cli: ok")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
