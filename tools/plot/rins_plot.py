#!/usr/bin/env python3
"""Figures and a self-contained HTML report of an output folder of rins.

    python3 rins_plot.py DIR [--compare DIR2 ...] [--from-command NAME]

Run by `rins plot DIR` and by the `--plots` option of the commands (tools/plot.hpp). It finds the
kind of folder from its files (tools/README.md, "rins plot"), writes DIR/plots/*.png and
DIR/report.html (the figures embedded as base64 data URIs: the report works wherever the folder
is moved) and prints one line. Matplotlib (Debian: python3-matplotlib) draws with the Agg
backend: no display is needed.

Exit status: 0 figures written; 1 the plotting failed; 2 DIR is not a folder of a kind it knows
or lacks a file; 3 numpy or matplotlib cannot be imported. Every failure prints one line on stderr.
"""

import argparse
import base64
import csv
import html
import io
import math
import os
import re
import sys
import time

PROG = "rins plot"


class FolderError(Exception):
    """DIR is not a plottable output folder (exit 2)."""


def fail(code, message):
    print(f"rins: {message}", file=sys.stderr)
    sys.exit(code)


# --------------------------------------------------------------------------------------------
# reading the files


def read_csv(path, text_columns=()):
    """The columns of a rins CSV as a dict name -> list (numbers as floats, empty cells NaN;
    the columns named in text_columns kept as strings)."""
    import numpy as np

    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise FolderError(f"{path}: empty file")
        rows = [r for r in reader if r]
    out = {}
    for j, name in enumerate(header):
        col = [r[j] if j < len(r) else "" for r in rows]
        if name in text_columns:
            out[name] = col
        else:
            out[name] = np.array([float(v) if v.strip() else math.nan for v in col], dtype=float)
    return out


def read_numeric_csv(path):
    """A CSV of numbers only (states.csv, nav.csv: large), fast, as a dict name -> array."""
    import numpy as np

    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[0] == 0:
        raise FolderError(f"{path}: no rows")
    return {name: data[:, j] for j, name in enumerate(header)}


def scenario_name(folder):
    """The `name:` of DIR/scenario.resolved.yaml (the folder's name if there is none)."""
    path = os.path.join(folder, "scenario.resolved.yaml")
    try:
        with open(path) as f:
            for line in f:
                m = re.match(r"^name:\s*(.+?)\s*$", line)
                if m:
                    return m.group(1).strip("'\"")
    except OSError:
        pass
    return os.path.basename(os.path.normpath(folder))


def detect_kind(folder):
    """The command that wrote `folder`, from its files."""
    has = lambda name: os.path.isfile(os.path.join(folder, name))  # noqa: E731
    if has("states.csv"):
        return "calibrate"
    if has("nees.csv") and has("nis.csv"):
        return "consistency"
    if has("allan.csv"):
        return "allan"
    if has("tune_trace.csv"):
        return "tune"
    if has("observability.csv"):
        return "observability"
    if has("nav.csv"):
        return "navigate"
    raise FolderError(
        f"{folder}: not an output folder rins plot knows (none of states.csv, nees.csv + nis.csv, allan.csv, "
        "tune_trace.csv, observability.csv, nav.csv)")


# --------------------------------------------------------------------------------------------
# figures

ARCSEC = math.pi / 180.0 / 3600.0
DEG_H = math.pi / 180.0 / 3600.0  # rad/s per deg/h
UG = 9.80665e-6                   # m/s² per µg

# calibration states of states.csv (SI) -> label, unit, scale (SI per unit)
CAL_GROUPS = [
    ("dbeta", "installation angles Δβ (residual to the prior)",
     [("dbeta_ax", "Δβ_ax"), ("dbeta_ay", "Δβ_ay")], "arcsec", ARCSEC),
    ("lever_arms", "lever arms of the y and z accelerometers about X (residual to the prior)",
     [("lever_y_y", "r_y·e_y"), ("lever_y_z", "r_y·e_z"), ("lever_z_y", "r_z·e_y"), ("lever_z_z", "r_z·e_z")],
     "mm", 1e-3),
    # the extra states of the full layouts (filter.layout: full, full_gyro_scale, full_scale); a group whose
    # states are not in states.csv is not drawn
    ("installation", "the other installation angles α, δ (residual to the prior)",
     [("alpha_ax", "α_ax"), ("alpha_ay", "α_ay"), ("delta_azx", "δ_azX"), ("delta_azy", "δ_azY")], "arcsec", ARCSEC),
    ("lever_arms_x", "lever-arm components along x (residual to the prior)",
     [("lever_x_x", "r_x·e_x"), ("lever_x_y", "r_x·e_y"), ("lever_y_x", "r_y·e_x")], "mm", 1e-3),
    ("gyro_scale", "gyro scale factor and misalignment K_g (residual to the prior)",
     [(f"gyro_scale_{a}{b}", f"K_g {a}{b}") for a in "xyz" for b in "xyz"], "ppm", 1e-6),
    ("accel_scale", "accelerometer scale factors k (residual to the prior)",
     [(f"accel_scale_{a}", f"k_{a}") for a in "xyz"], "ppm", 1e-6),
    ("gyro_drift", "gyro drift (residual to the prior)",
     [("gyro_bias_x", "ε_x"), ("gyro_bias_y", "ε_y"), ("gyro_bias_z", "ε_z")], "°/h", DEG_H),
    ("accel_bias", "accelerometer bias (residual to the prior)",
     [("accel_bias_x", "∇_x"), ("accel_bias_y", "∇_y"), ("accel_bias_z", "∇_z")], "µg", UG),
]

FIGSIZE = (12, 7)   # inches; at DPI 100: 1200 × 700 px
DPI = 100


class Report:
    """The figures made so far and the HTML sections."""

    def __init__(self, folder):
        self.folder = folder
        self.plots = os.path.join(folder, "plots")
        os.makedirs(self.plots, exist_ok=True)
        self.figures = []   # (file name, caption)
        self.sections = []  # HTML fragments before the figures

    def save(self, fig, name, caption):
        import matplotlib.pyplot as plt

        path = os.path.join(self.plots, name)
        tmp = os.path.join(self.plots, f".{name}.tmp.{os.getpid()}")
        fig.savefig(tmp, dpi=DPI, format="png")
        plt.close(fig)
        os.replace(tmp, path)
        self.figures.append((name, caption))


def time_axis(t):
    """Times in minutes when the run is longer than 10 min, else seconds: (values, label)."""
    import numpy as np

    t = np.asarray(t)
    span = t[-1] - t[0] if len(t) else 0.0
    return (t / 60.0, "time [min]") if span > 600 else (t, "time [s]")


def robust_limits(values_list, pad=0.15):
    """y-limits that hold every finite value of the arrays in values_list, padded."""
    import numpy as np

    vals = np.concatenate([np.asarray(v, dtype=float).ravel() for v in values_list])
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return None
    lo, hi = float(vals.min()), float(vals.max())
    span = hi - lo if hi > lo else max(abs(hi), 1e-12)
    return lo - pad * span, hi + pad * span


def shade_z_down(ax, moves, scale, t_end):
    """Shade the Z-down periods (outer gimbal at 180°) and mark the X flips on `ax`."""
    if moves is None:
        return
    first = True
    flips = [(s, e, a) for s, e, ax_name, a in moves if ax_name == "x"]
    # Z is down between the end of a flip that leaves theta_x at 180° and the start of the next flip
    state_down = False
    down_from = None
    for k, (s, e, angle) in enumerate(flips):
        ax.axvspan(s * scale, e * scale, color="tab:orange", alpha=0.35, lw=0,
                   label="X flip" if k == 0 else None)
        if state_down and down_from is not None:
            ax.axvspan(down_from * scale, s * scale, color="0.85", alpha=0.6, lw=0,
                       label="Z down" if first else None)
            first = False
        state_down = not state_down
        down_from = e if state_down else None
    if state_down and down_from is not None:
        ax.axvspan(down_from * scale, t_end * scale, color="0.85", alpha=0.6, lw=0,
                   label="Z down" if first else None)


def read_moves(folder):
    path = os.path.join(folder, "moves.csv")
    if not os.path.isfile(path):
        return None
    m = read_csv(path, text_columns=("axis",))
    return [(float(s), float(e), a.strip().lower(), float(g))
            for s, e, a, g in zip(m["t_start"], m["t_end"], m["axis"], m["angle_deg"])]


def plot_calibration_states(rep, states):
    import matplotlib.pyplot as plt
    import numpy as np

    t = states["t"]
    tt, tlabel = time_axis(t)
    after = t >= t[0] + 0.1 * (t[-1] - t[0])  # the y-range: the last 90 % of the run and the truth
    for key, title, members, unit, scale in CAL_GROUPS:
        if not any(col in states for col, _ in members):
            continue  # a state of another layout
        n = len(members)
        cols = 2 if n >= 4 else 1
        rows = (n + cols - 1) // cols
        fig, axes = plt.subplots(rows, cols, figsize=FIGSIZE, sharex=True, squeeze=False)
        for ax, (col, label) in zip(axes.ravel(), members):
            if col not in states:
                ax.set_visible(False)
                continue
            est = states[col] / scale
            sig3 = 3.0 * states[col + "_sigma"] / scale
            ax.fill_between(tt, est - sig3, est + sig3, color="tab:blue", alpha=0.2, lw=0, label="estimate ± 3σ")
            ax.plot(tt, est, color="tab:blue", lw=1.2, label="estimate")
            lim_sets = [est[after] - sig3[after], est[after] + sig3[after]]
            if col + "_true" in states:
                truth = states[col + "_true"] / scale
                ax.plot(tt, truth, color="k", ls="--", lw=1.2, label="truth")
                lim_sets.append(truth)
            lim = robust_limits(lim_sets)
            if lim:
                ax.set_ylim(*lim)
            truth_text = ""
            if col + "_true" in states:
                truth_text = f", truth {truth[-1]:.3g}"
            ax.set_title(f"{label}: final {est[-1]:.3g} ± {sig3[-1]:.2g} {unit} (3σ){truth_text}", fontsize=10)
            if lim and sig3[-1] > 0 and 2 * sig3[-1] < 0.05 * (lim[1] - lim[0]):
                zoom_converged(ax, tt, est, sig3, truth if col + "_true" in states else None, unit, lim)
            ax.set_ylabel(f"{label} [{unit}]")
            ax.grid(True, alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel(tlabel)
        handles, labels = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9, frameon=False)
        for ax in axes.ravel()[n:]:
            ax.set_visible(False)
        fig.suptitle(f"Calibration states: {title}; y-range from 10 % of the run", fontsize=12)
        fig.tight_layout(rect=(0, 0.04, 1, 1))
        rep.save(fig, f"states_{key}.png",
                 f"{title}: the online filter's estimate against time with its ±3σ envelope"
                 + (" and the truth" if any(c + "_true" in states for c, _ in members) else "")
                 + f", in {unit}.")


def zoom_converged(ax, tt, est, sig3, truth, unit, lim):
    """An inset of the converged part (from where 3σ stays below 3× its final value), where the
    envelope is too thin to see on the main axes; placed where the main curve is not."""
    import numpy as np

    above = np.nonzero(sig3 > 3.0 * sig3[-1])[0]
    k0 = int(above[-1]) + 1 if above.size else 0
    k0 = min(k0, len(tt) - 2)
    tail_mid = float(np.nanmean(est[len(est) // 2:]))
    upper = (tail_mid - lim[0]) / (lim[1] - lim[0]) < 0.5  # the curve is low: the inset goes high
    box = [0.5, 0.56, 0.48, 0.38] if upper else [0.5, 0.06, 0.48, 0.38]
    ins = ax.inset_axes(box)
    t, e, s3 = tt[k0:], est[k0:], sig3[k0:]
    ins.fill_between(t, e - s3, e + s3, color="tab:blue", alpha=0.2, lw=0)
    ins.plot(t, e, color="tab:blue", lw=1.0)
    sets = [e - s3, e + s3]
    if truth is not None:
        ins.plot(t, truth[k0:], color="k", ls="--", lw=1.0)
        sets.append(truth[k0:])
    zl = robust_limits(sets, pad=0.1)
    if zl:
        ins.set_ylim(*zl)
    ins.set_xlim(t[0], t[-1])
    ins.tick_params(labelsize=7)
    ins.set_title(f"zoom: converged part [{unit}]", fontsize=8, pad=2)
    ins.grid(True, alpha=0.3)
    _, connectors = ax.indicate_inset_zoom(ins, edgecolor="0.5")
    for c in connectors:  # the box says where; lines across the panel would only clutter it
        c.set_visible(False)


def horizontal_velocity_error(nav):
    """mm/s: the horizontal velocity error (with a truth) or the horizontal speed (base at rest)."""
    import numpy as np

    if "dv_e" in nav:
        return 1e3 * nav["dv_e"], 1e3 * nav["dv_n"], True
    return 1e3 * nav["v_e"], 1e3 * nav["v_n"], False


def plot_calibrate_velocity(rep, folder):
    import matplotlib.pyplot as plt
    import numpy as np

    navs = {}
    for which in ("prior", "final"):
        path = os.path.join(folder, f"nav_{which}.csv")
        if not os.path.isfile(path):
            raise FolderError(f"{path}: missing (rins calibrate writes it)")
        navs[which] = read_numeric_csv(path)
    moves = read_moves(folder)
    t = navs["prior"]["t"]
    tt, tlabel = time_axis(t)
    scale = tt[-1] / t[-1] if t[-1] != 0 else 1.0
    colors = {"prior": "tab:red", "final": "tab:green"}

    # 1. horizontal velocity error of the two re-runs
    fig, ax = plt.subplots(figsize=FIGSIZE)
    shade_z_down(ax, moves, scale, t[-1])
    truth = True
    for which, nav in navs.items():
        e, n, truth = horizontal_velocity_error(nav)
        ax.plot(time_axis(nav["t"])[0], np.hypot(e, n), color=colors[which], lw=1.0,
                label=f"with the {which} calibration (max {np.nanmax(np.hypot(e, n)):.2f} mm/s)")
    ax.set_xlabel(tlabel)
    what = "horizontal velocity error" if truth else "horizontal speed (base at rest)"
    ax.set_ylabel(f"{what} [mm/s]")
    ax.set_title(f"Free-inertial re-runs of the data: {what}, prior vs final calibration")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=9)
    fig.tight_layout()
    rep.save(fig, "velocity_error.png",
             f"The {what} (mm/s) of the two navigation re-runs, nav_prior.csv and nav_final.csv; grey: Z down, "
             "orange: the X flips (moves.csv).")

    if not moves:
        return
    flips = [(s, e) for s, e, a, _ in moves if a == "x"]
    # 2. the Z-down fluctuation (paper Fig 10): the first Z-down period, east and north components
    if len(flips) >= 1:
        start = flips[0][1]
        end = flips[1][0] if len(flips) >= 2 else t[-1]
        fig, axes = plt.subplots(2, 1, figsize=FIGSIZE, sharex=True)
        for ax, comp, name in zip(axes, (0, 1), ("east", "north")):
            for which, nav in navs.items():
                sel = (nav["t"] >= start) & (nav["t"] <= end)
                tw = nav["t"][sel] - start
                v = horizontal_velocity_error(nav)[comp][sel]
                if tw.size > 3:  # less the slow Schuler drift of the initial attitude error
                    v = v - np.polyval(np.polyfit(tw, v, 2), tw)
                ax.plot(tw, v, color=colors[which], lw=1.0,
                        label=f"{which} calibration (peak-to-peak {np.ptp(v):.2f} mm/s)")
            ax.set_ylabel(f"δv_{name[0].upper()} less its trend [mm/s]")
            ax.set_title(f"{name} velocity error during the first Z-down period, less a quadratic trend "
                         "(the Schuler drift of the initial attitude error)", fontsize=10)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper left", fontsize=9)
        axes[-1].set_xlabel(f"time since the end of the first X flip (t = {start:.1f} s) [s]")
        fig.suptitle("Z-down fluctuation of the velocity error (paper Fig 10): Δβ makes it, the calibration removes it",
                     fontsize=12)
        fig.tight_layout()
        rep.save(fig, "z_down_fluctuation.png",
                 "Paper Fig 10: east and north velocity error (mm/s) through the first Z-down period, "
                 "less a quadratic trend fitted over the period, with the prior and with the final calibration.")
    if not flips:
        return
    # 3. the stages at the flips (paper Figs 12-13): a window around each of the first two flips
    fig, axes = plt.subplots(2, min(2, len(flips)), figsize=FIGSIZE, squeeze=False)
    for k, (s, e) in enumerate(flips[:2]):
        w0, w1 = s - 20.0, e + 20.0
        for row, (comp, name) in enumerate(((0, "E"), (1, "N"))):
            ax = axes[row][k]
            ax.axvspan(0.0, e - s, color="tab:orange", alpha=0.3, lw=0, label="X flip")
            for which, nav in navs.items():
                sel = (nav["t"] >= w0) & (nav["t"] <= w1)
                tw = nav["t"][sel] - s
                v = horizontal_velocity_error(nav)[comp][sel]
                before = tw < 0.0
                if before.sum() > 2:  # less the linear trend of the 20 s before the flip
                    v = v - np.polyval(np.polyfit(tw[before], v[before], 1), tw)
                after = tw > e - s + 5.0
                step = float(np.mean(v[after])) if after.any() else math.nan
                ax.plot(tw, v, color=colors[which], lw=1.2,
                        label=f"{which} calibration (stage {step:+.2f} mm/s)")
            ax.set_xlabel(f"time from the start of flip {k + 1} (t = {s:.1f} s) [s]")
            ax.set_ylabel(f"δv_{name} less the trend before [mm/s]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8)
            if row == 0:
                ax.set_title(f"flip {k + 1} about X ({'Z up → down' if k % 2 == 0 else 'Z down → up'})", fontsize=10)
    fig.suptitle("Velocity stages at the X flips (paper Figs 12–13): the lever arms make them, the calibration "
                 "removes them", fontsize=12)
    fig.tight_layout()
    rep.save(fig, "flip_stages.png",
             "Paper Figs 12–13: east and north velocity error (mm/s) from 20 s before to 20 s after each of the "
             "first two X flips, less the linear trend of the 20 s before the flip, with the prior and with the final "
             "calibration; the stage is the mean offset from 5 s after the flip.")


def table_html(rows, header, caption=None):
    out = ["<table>"]
    if caption:
        out.append(f"<caption>{html.escape(caption)}</caption>")
    out.append("<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>")
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def number(v, decimals):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{decimals}f}"


def calibrate_table(rep, folder):
    path = os.path.join(folder, "table.csv")
    if not os.path.isfile(path):
        return
    t = read_csv(path, text_columns=("parameter", "unit", "observability"))
    decimals = {"deg/h": 5, "deg": 2, "ug": 2}
    obs = t.get("observability")  # the online σ/σ₀ class (empty for the polar forms)
    rows = []
    for i, name in enumerate(t["parameter"]):
        unit = t["unit"][i]
        d = decimals.get(unit, 3)
        cells = [name, number(t["truth"][i], d)]
        for m in ("online", "smoothed", "fit"):
            est, s3 = t[m][i], t[m + "_3sigma"][i]
            cells.append("-" if math.isnan(est) else f"{est:.{d}f} ± {s3:.{d}f}")
        cells.append("µg" if unit == "ug" else "°/h" if unit == "deg/h" else unit)
        if obs is not None:
            ratio = t["sigma_ratio"][i]
            cells.append("" if not obs[i] else f"{obs[i]} (σ/σ₀ {ratio:.2g})")
        rows.append(cells)
    header = ["parameter", "truth", "online ± 3σ", "smoothed ± 3σ", "paper fit ± 3σ", "unit"]
    if obs is not None:
        header.append("data (online σ/σ₀)")
    rep.sections.append(
        "<h2>Calibration table</h2>\n" + table_html(
            rows, header,
            "Residuals to the prior (compensated − prior; truth = true − prior), from table.csv; the last "
            "column classifies how much the run informed each state (σ/σ₀ below 0.1 observable, above 0.5 "
            "unobservable)"))


def summary_text(rep, folder, name="summary.txt"):
    path = os.path.join(folder, name)
    if os.path.isfile(path):
        with open(path, encoding="utf-8", errors="replace") as f:
            rep.sections.append(f"<h2>Printed result ({html.escape(name)})</h2>\n<pre>{html.escape(f.read())}</pre>")


def plot_calibrate(rep, folder, compare):
    states = read_numeric_csv(os.path.join(folder, "states.csv"))
    calibrate_table(rep, folder)
    plot_calibration_states(rep, states)
    plot_calibrate_velocity(rep, folder)
    summary_text(rep, folder)


def plot_navigate(rep, folder, compare):
    import matplotlib.pyplot as plt
    import numpy as np

    folders = [folder] + list(compare)
    runs = []
    for f in folders:
        path = os.path.join(f, "nav.csv")
        if not os.path.isfile(path):
            raise FolderError(f"{path}: missing (--compare needs navigate folders)")
        runs.append((scenario_name(f), read_numeric_csv(path)))
    truth = all("phi_u_arcsec" in nav for _, nav in runs)
    summary = []
    # azimuth error (paper Fig 6) and the level attitude errors
    if truth:
        fig, ax = plt.subplots(figsize=FIGSIZE)
        for name, nav in runs:
            tt, tlabel = time_axis(nav["t"])
            ax.plot(tt, nav["phi_u_arcsec"], lw=1.2, label=f"{name} (final {nav['phi_u_arcsec'][-1]:.1f}″)")
        ax.set_xlabel(tlabel)
        ax.set_ylabel("azimuth error φ_U [arcsec]")
        ax.set_title("Azimuth error of free-inertial navigation" +
                     (" (paper Fig 6: X locked vs X flipping)" if len(runs) > 1 else ""))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=9)
        fig.tight_layout()
        rep.save(fig, "azimuth_error.png",
                 "Azimuth (up) attitude error φ_U (arcsec) against time" +
                 (", one line per folder: " + ", ".join(n for n, _ in runs) if len(runs) > 1 else "") + ".")
        fig, axes = plt.subplots(2, 1, figsize=FIGSIZE, sharex=True)
        for ax, col, label in zip(axes, ("phi_e_arcsec", "phi_n_arcsec"), ("φ_E", "φ_N")):
            for name, nav in runs:
                ax.plot(time_axis(nav["t"])[0], nav[col], lw=1.0, label=name)
            ax.set_ylabel(f"{label} [arcsec]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=9)
        axes[-1].set_xlabel(time_axis(runs[0][1]["t"])[1])
        fig.suptitle("Level attitude errors (east, north)", fontsize=12)
        fig.tight_layout()
        rep.save(fig, "level_attitude_error.png", "East and north attitude errors φ_E, φ_N (arcsec) against time.")
    fig, ax = plt.subplots(figsize=FIGSIZE)
    for name, nav in runs:
        e, n, have = horizontal_velocity_error(nav)
        h = np.hypot(e, n)
        tt, tlabel = time_axis(nav["t"])
        ax.plot(tt, h, lw=1.0, label=f"{name} (max {np.nanmax(h):.2f} mm/s)")
        summary.append([name, f"{np.nanmax(h):.3f}", f"{h[-1]:.3f}",
                        f"{nav['phi_u_arcsec'][-1]:.2f}" if "phi_u_arcsec" in nav else "-"])
    what = "horizontal velocity error" if truth else "horizontal speed (base at rest)"
    ax.set_xlabel(tlabel)
    ax.set_ylabel(f"{what} [mm/s]")
    ax.set_title(f"Free-inertial navigation: {what}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    fig.tight_layout()
    rep.save(fig, "velocity_error.png", f"The {what} (mm/s) against time.")
    rep.sections.append("<h2>Summary</h2>\n" + table_html(
        summary, ["scenario", f"max {what} [mm/s]", "final [mm/s]", "final azimuth error [arcsec]"]))


def plot_consistency(rep, folder, compare):
    import matplotlib.pyplot as plt
    import numpy as np

    from matplotlib.ticker import FuncFormatter, NullFormatter

    nees = read_numeric_csv(os.path.join(folder, "nees.csv"))
    nis = read_numeric_csv(os.path.join(folder, "nis.csv"))
    checks = [c[:-6] for c in nees if c.endswith("_lower")]
    info = {}  # check -> "dof N, X % of epochs inside" from summary.csv
    spath = os.path.join(folder, "summary.csv")
    if os.path.isfile(spath):
        sm = read_csv(spath, text_columns=("check", "test"))
        for i, c in enumerate(sm["check"]):
            parts = []
            if not math.isnan(sm["dof"][i]):
                parts.append(f"dof {sm['dof'][i]:.0f}")
            if not math.isnan(sm["inside"][i]):
                parts.append(f"{100 * sm['inside'][i]:.0f} % of epochs inside")
            if sm["test"][i]:
                parts.append(f"test: {sm['test'][i]}")
            info[c] = ", ".join(parts)
    tt, tlabel = time_axis(nees["t"])
    cols = 3
    rows = (len(checks) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(15, 3.2 * rows + 1), sharex=True, squeeze=False)
    for ax, c in zip(axes.ravel(), checks):
        ax.fill_between(tt, nees[c + "_lower"], nees[c + "_upper"], color="tab:green", alpha=0.2, lw=0,
                        label="95 % band")
        ax.plot(tt, nees[c], color="tab:blue", lw=1.0, label="ANEES before the ZUPT")
        ax.plot(tt, nees[c + "_post"], color="tab:purple", lw=0.8, alpha=0.7, label="after the ZUPT")
        ax.set_yscale("log")
        plain = FuncFormatter(lambda v, _: f"{v:g}")  # 3, not 3×10⁰
        ax.yaxis.set_major_formatter(plain)
        lo, hi = ax.get_ylim()
        ax.yaxis.set_minor_formatter(plain if hi / lo < 30 else NullFormatter())  # labels between decades: few decades only
        ax.tick_params(axis="y", which="minor", labelsize=7)
        ax.set_title(f"{c} ({info[c]})" if info.get(c) else c, fontsize=9)
        ax.set_ylabel("average NEES [–]")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes.ravel()[len(checks):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel(tlabel)
    axes[0][0].legend(loc="best", fontsize=8)
    fig.suptitle("Average NEES per block over the Monte Carlo runs, with the 95 % band of the average", fontsize=12)
    fig.tight_layout()
    rep.save(fig, "nees.png", "Average NEES of the whole state and of each block against time (log scale), before "
             "and after each epoch's ZUPT, with the two-sided 95 % band of the average over the runs (nees.csv).")
    fig, ax = plt.subplots(figsize=FIGSIZE)
    tt, tlabel = time_axis(nis["t"])
    ax.fill_between(tt, nis["nis_lower"], nis["nis_upper"], color="tab:green", alpha=0.2, lw=0, label="95 % band")
    ax.plot(tt, nis["nis"], color="tab:blue", lw=0.8, label="average NIS of the ZUPTs")
    ax.axhline(3.0, color="k", ls=":", lw=1, label="expected (3 DOF)")
    ax.set_xlabel(tlabel)
    ax.set_ylabel("average NIS [–]")
    ax.set_title("Average NIS of the ZUPT innovations over the runs" + (f" ({info['nis']})" if info.get("nis") else ""))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    fig.tight_layout()
    rep.save(fig, "nis.png", "Average NIS of the ZUPTs against time with the 95 % band (nis.csv).")
    path = os.path.join(folder, "summary.csv")
    if os.path.isfile(path):
        s = read_csv(path, text_columns=("check", "test"))
        keys = ["check", "dof", "mean", "lower", "upper", "inside", "test", "last", "last_lower", "last_upper"]
        rows = [[s[k][i] if k in ("check", "test") else number(s[k][i], 3) for k in keys] for i in range(len(s["check"]))]
        rep.sections.append("<h2>Consistency table (summary.csv)</h2>\n" + table_html(rows, keys))


def plot_allan(rep, folder, compare):
    import matplotlib.pyplot as plt
    import numpy as np

    a = read_numeric_csv(os.path.join(folder, "allan.csv"))
    fits = {}
    path = os.path.join(folder, "allan_fit.csv")
    if os.path.isfile(path):
        f = read_csv(path, text_columns=("sensor", "unit", "supported"))
        for i, s in enumerate(f["sensor"]):
            fits[s] = {k: f[k][i] for k in f if k not in ("sensor", "unit")}
    bumps = {}
    path = os.path.join(folder, "allan_bumps.csv")
    if os.path.isfile(path):
        b = read_csv(path, text_columns=("sensor",))
        for i, s in enumerate(b["sensor"]):
            bumps.setdefault(s, []).append((b["tau_first_s"][i], b["tau_last_s"][i], b["tau_peak_s"][i],
                                            b["excess"][i], b["excess_db"][i]))
    tau = a["tau_s"]
    sensors = [("gyro_x", "gyro_x_deg_h"), ("gyro_y", "gyro_y_deg_h"), ("gyro_z", "gyro_z_deg_h"),
               ("accel_x", "accel_x_ug"), ("accel_y", "accel_y_ug"), ("accel_z", "accel_z_ug")]
    fig, axes = plt.subplots(2, 3, figsize=(15, 9), squeeze=False)
    rows = []
    bump_rows = []
    c2 = 2.0 * math.log(2.0) / math.pi
    for ax, (s, col) in zip(axes.ravel(), sensors):
        gyro = s.startswith("gyro")
        unit = "°/h" if gyro else "µg"
        ax.loglog(tau, a[col], "o-", color="k", ms=3, lw=1.0, label="Allan deviation")
        for k, (lo, hi, peak, excess, db) in enumerate(bumps.get(s, [])):
            ax.axvspan(lo / 1.15, hi * 1.15, color="tab:purple", alpha=0.15,
                       label="bump, left out of the fit" if k == 0 else None)
            bump_rows.append([s, f"{lo:.4g} … {hi:.4g} s", f"{peak:.4g} s", f"×{excess:.3g} ({db:.2f} dB)"])
        if s in fits:
            # an unsupported term is an empty cell (NaN): no line, "unsupported" in the table
            Q, N, B, K, R = (0.0 if math.isnan(v) else v for v in
                             (fits[s]["quantization_Q"], fits[s]["white_N"], fits[s]["bias_instability_B"],
                              fits[s]["rate_random_walk_K"], fits[s]["rate_ramp_R"]))
            if Q > 0:
                ax.loglog(tau, math.sqrt(3.0) * Q / tau, "--", color="tab:brown",
                          label=(f"quantization Q = {Q:.3g}″" if gyro else f"quantization Q = {Q:.3g} µg·s"))
            if N > 0:
                ax.loglog(tau, N / np.sqrt(tau), "--", color="tab:blue",
                          label=(f"ARW N = {N / 60:.3g} °/√h" if gyro else f"VRW N = {N:.3g} µg/√Hz"))
            if B > 0:
                ax.loglog(tau, np.full_like(tau, math.sqrt(c2) * B), "--", color="tab:orange",
                          label=f"bias instability B = {B:.3g} {unit}")
            if K > 0:
                ax.loglog(tau, K * np.sqrt(tau / 3.0), "--", color="tab:red",
                          label=(f"RRW K = {K * 60:.3g} °/h/√h" if gyro else f"RRW K = {K:.3g} µg/√s"))
            if R > 0:
                ax.loglog(tau, R * tau / math.sqrt(2.0), "--", color="tab:pink",
                          label=(f"rate ramp R = {R * 3600:.3g} °/h/h" if gyro else f"rate ramp R = {R:.3g} µg/s"))
            ax.loglog(tau, np.sqrt(3.0 * Q ** 2 / tau ** 2 + N ** 2 / tau + c2 * B ** 2 + K ** 2 * tau / 3.0 +
                                   R ** 2 * tau ** 2 / 2.0), "-", color="tab:green", lw=1.5, alpha=0.7,
                      label="fitted model")

            def shown(v, text):
                return text if v > 0 else "unsupported"

            rows.append([s, shown(Q, f"{Q:.4g}″" if gyro else f"{Q:.4g} µg·s"),
                         shown(N, f"{N / 60:.4g} °/√h" if gyro else f"{N:.4g} µg/√Hz"),
                         shown(B, f"{B:.4g} {unit}"),
                         shown(K, f"{K * 60:.4g} °/h/√h" if gyro else f"{K:.4g} µg/√s"),
                         shown(R, f"{R * 3600:.4g} °/h/h" if gyro else f"{R:.4g} µg/s")])
        ax.set_title(s, fontsize=10)
        ax.set_xlabel("averaging time τ [s]")
        ax.set_ylabel(f"σ(τ) [{unit}]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    fig.suptitle("Overlapping Allan deviation with the fitted IEEE 952 terms "
                 "(3Q²/τ² + N²/τ + (2 ln2/π) B² + K²τ/3 + R²τ²/2)", fontsize=12)
    fig.tight_layout()
    rep.save(fig, "allan.png", "Allan deviation per sensor (log–log; gyros in °/h, accelerometers in µg) with the "
             "fitted quantization, white-noise (ARW/VRW), bias-instability, rate-random-walk and rate-ramp lines of "
             "the terms the curve supports, and the bumps left out of the fit shaded (allan.csv, allan_fit.csv, "
             "allan_bumps.csv).")
    if rows:
        rep.sections.append("<h2>Fitted noise terms (allan_fit.csv)</h2>\n" +
                            table_html(rows, ["sensor", "quantization Q", "ARW / VRW N", "bias instability B",
                                              "rate random walk K", "rate ramp R"]))
    if bump_rows:
        rep.sections.append("<h2>Bumps left out of the fit (allan_bumps.csv)</h2>\n" +
                            table_html(bump_rows, ["sensor", "τ range", "peak at", "excess at the peak"]))


def plot_tune(rep, folder, compare):
    import matplotlib.pyplot as plt
    import numpy as np

    t = read_csv(os.path.join(folder, "tune_trace.csv"), text_columns=("stage",))
    ev = t["evaluation"]
    params = [k for k in t if k not in ("evaluation", "stage", "log_likelihood", "objective")]
    stages = t["stage"]
    fig, axes = plt.subplots(2, 1, figsize=FIGSIZE, sharex=True)
    ax = axes[0]
    ll_abs = t["log_likelihood"]
    top = float(np.nanmax(ll_abs)) if np.isfinite(ll_abs).any() else 0.0
    ll = ll_abs - top  # relative to the best: no offset in the axis labels
    for stage in dict.fromkeys(stages):
        sel = np.array([s == stage for s in stages])
        ax.plot(ev[sel], ll[sel], "o", ms=3, label=f"{stage}")
    best = np.fmax.accumulate(np.where(np.isfinite(ll), ll, -np.inf))
    ax.plot(ev, np.where(np.isfinite(best), best, np.nan), "-", color="k", lw=1, label="best so far")
    ax.set_ylabel(f"log-likelihood − best ({top:.6g}) [–]")
    finite = ll[np.isfinite(ll)]
    title = "Likelihood trace of the search"
    if finite.size > 20:  # the early, far-off evaluations would flatten the rest
        lo = np.percentile(finite, 10)
        ax.set_ylim(lo - 0.05 * (finite.max() - lo), finite.max() + 0.05 * (finite.max() - lo))
        title += f" (y-range from the 10th percentile: {int((finite < lo - 0.05 * (finite.max() - lo)).sum())} " \
                 "evaluations below it)"
    failed = int((~np.isfinite(ll)).sum())
    if failed:
        title += f"; {failed} evaluations whose filter failed have no likelihood"
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax = axes[1]
    ratios = []
    for p in params:
        v = t[p]
        ax.plot(ev, v / v[0], "-", lw=1, label=f"{p} (start {v[0]:.3g})")
        ratios.append(v / v[0])
    r = np.concatenate(ratios) if ratios else np.array([1.0])
    r = r[np.isfinite(r) & (r > 0)]
    if r.size and r.max() / r.min() > 10:  # a log axis only when the values span decades
        ax.set_yscale("log")
    ax.set_ylabel("value / start value [–]")
    ax.set_xlabel("evaluation (filter run)")
    ax.set_title("Tuned parameters, relative to their start values", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.suptitle("rins tune: noise parameters by innovation likelihood", fontsize=12)
    fig.tight_layout()
    rep.save(fig, "tune_trace.png", "Innovation log-likelihood of every filter run of the search, by stage, with "
             "the best so far; and each tuned parameter relative to its start value (tune_trace.csv).")
    k = int(np.nanargmax(np.where(np.isfinite(ll), ll, -np.inf))) if np.isfinite(ll).any() else 0
    rows = [[p, f"{t[p][0]:.4g}", f"{t[p][k]:.4g}"] for p in params]
    rep.sections.append(f"<h2>Best evaluation ({int(ev[k])}, log-likelihood {ll_abs[k]:.6g})</h2>\n" +
                        table_html(rows, ["parameter (its key's unit)", "start", "best in the trace"]))


def plot_observability(rep, folder, compare):
    import matplotlib.pyplot as plt
    import numpy as np

    o = read_csv(os.path.join(folder, "observability.csv"), text_columns=("scheme", "state", "unit", "class"))
    rows = [i for i in range(len(o["scheme"])) if not math.isnan(o["sigma0"][i])]
    schemes = list(dict.fromkeys(o["scheme"][i] for i in rows))
    states = list(dict.fromkeys(o["state"][i] for i in rows))
    ratio = {(o["scheme"][i], o["state"][i]): o["ratio"][i] for i in rows}
    fig, ax = plt.subplots(figsize=(14, 7))
    width = 0.8 / max(1, len(schemes))
    x = np.arange(len(states))
    for j, s in enumerate(schemes):
        vals = [ratio.get((s, st), np.nan) for st in states]
        ax.bar(x + (j - (len(schemes) - 1) / 2) * width, vals, width, label=s)
    ax.axhline(0.1, color="tab:green", ls="--", lw=1, label="observable below 0.1")
    ax.axhline(0.5, color="tab:red", ls="--", lw=1, label="unobservable above 0.5")
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xticklabels(states, rotation=30, ha="right")
    ax.set_ylabel("σ_T / σ₀ [–]")
    ax.set_title("Degree of observability: σ_T/σ₀ of every calibration state per rotation scheme")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    fig.tight_layout()
    rep.save(fig, "observability.png", "σ_T/σ₀ (log scale) of each calibration state under each scheme, with the "
             "class thresholds (observability.csv).")
    table = []
    for st in states:
        cells = [st]
        for s in schemes:
            i = next((i for i in rows if o["scheme"][i] == s and o["state"][i] == st), None)
            cells.append("-" if i is None else f"{o['ratio'][i]:.3f} ({o['class'][i]})")
        table.append(cells)
    rep.sections.append("<h2>σ_T/σ₀ and class (observability.csv)</h2>\n" + table_html(table, ["state"] + schemes))


PLOTTERS = {"calibrate": plot_calibrate, "navigate": plot_navigate, "consistency": plot_consistency,
            "allan": plot_allan, "tune": plot_tune, "observability": plot_observability}

CSS = """body{font-family:sans-serif;margin:2em;max-width:1300px;color:#222}
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}
th{background:#eee}td:first-child{text-align:left}caption{text-align:left;font-style:italic;padding:4px 0}
figure{margin:2em 0}img{max-width:100%;border:1px solid #ddd}figcaption{font-size:90%;color:#444}
pre{background:#f6f6f6;padding:1em;overflow-x:auto;font-size:85%}"""


def write_html(rep, kind, compare, elapsed_s):
    title = f"rins {kind}: {scenario_name(rep.folder)}"
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             f"<title>{html.escape(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>",
             f"<h1>{html.escape(title)}</h1>",
             f"<p>Output folder <code>{html.escape(os.path.abspath(rep.folder))}</code>"
             + (", compared with " + ", ".join(f"<code>{html.escape(c)}</code>" for c in compare) if compare else "")
             + f"; {len(rep.figures)} figures (also as PNG in <code>plots/</code>), drawn in {elapsed_s:.1f} s "
             f"by rins_plot.py.</p>"]
    parts += rep.sections
    parts.append("<h2>Figures</h2>")
    for name, caption in rep.figures:
        with open(os.path.join(rep.plots, name), "rb") as f:
            data = base64.b64encode(f.read()).decode("ascii")
        parts.append(f'<figure id="{html.escape(name)}"><img src="data:image/png;base64,{data}" '
                     f'alt="plots/{html.escape(name)}"><figcaption><b>plots/{html.escape(name)}</b>: '
                     f"{html.escape(caption)}</figcaption></figure>")
    parts += ["</body>", "</html>", ""]
    path = os.path.join(rep.folder, "report.html")
    tmp = os.path.join(rep.folder, f".report.html.tmp.{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(parts))
    os.replace(tmp, path)
    return path


def main():
    ap = argparse.ArgumentParser(prog="rins_plot.py", description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--compare", action="append", default=[])
    ap.add_argument("--from-command", default="")
    args = ap.parse_args()
    who = f"{args.from_command} --plots" if args.from_command else "plot"
    keep = "; the numerical outputs are written and unchanged" if args.from_command else ""
    start = time.monotonic()
    try:  # the folder first: it needs no matplotlib
        if not os.path.isdir(args.dir):
            raise FolderError(f"{args.dir}: not a directory")
        kind = detect_kind(args.dir)
        for c in args.compare:
            if not os.path.isdir(c):
                raise FolderError(f"--compare {c}: not a directory")
            if detect_kind(c) != kind:
                raise FolderError(f"--compare {c}: a {detect_kind(c)} folder, not {kind} like {args.dir}")
        if args.compare and kind != "navigate":
            raise FolderError(f"--compare draws navigate folders together; {args.dir} is a {kind} folder")
    except FolderError as e:
        fail(2, f"{who}: no figures made: {e}{keep}")
    try:
        import numpy  # noqa: F401
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401
    except Exception as e:  # ImportError, or a broken installation
        fail(3, f"{who}: no figures made: {sys.executable} cannot import matplotlib/numpy ({type(e).__name__}: {e}); "
                f"install python3-matplotlib (Debian) or set RINS_PYTHON to a python that has it{keep}")
    try:
        rep = Report(args.dir)
        PLOTTERS[kind](rep, args.dir, args.compare)
        # PNGs of an earlier run that this one did not draw would contradict it
        made = {n for n, _ in rep.figures}
        for n in os.listdir(rep.plots):
            if n.endswith(".png") and n not in made:
                os.remove(os.path.join(rep.plots, n))
        report = write_html(rep, kind, args.compare, time.monotonic() - start)
    except FolderError as e:
        fail(2, f"{who}: no figures made: {e}{keep}")
    except Exception as e:  # one line; RINS_PLOT_DEBUG=1 for the traceback
        if os.environ.get("RINS_PLOT_DEBUG"):
            import traceback

            traceback.print_exc()
        fail(1, f"{who}: figures failed: {type(e).__name__}: {e}{keep}")
    print(f"plots: {len(rep.figures)} figures in {rep.plots}, report {report} ({time.monotonic() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
