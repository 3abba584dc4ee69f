"""The report's figures, for one run or overlaying several: what an engineer looks at first.

- ``path``: the load's path in the plane, reference and actual, with a zoom of each spec window
  (the deviation from the reference point, with the spec's circle);
- ``joints``: both joints against their references, and the tracking errors;
- ``abs_error``: the absolute error with zooms on the spec windows (paper Fig. 7a);
- ``line_error``: the line error against its spec (Fig. 7b);
- ``commands``: both amplifier commands with the amplifier's limits, and which motor it served;
- ``estimation``: the estimator's error on every estimated physical state (the co-simulation knows
  the truth), and the augmented states (disturbances, friction, payload) as estimates;
- ``step_times``: the distribution of controller step times against the sample period.

Every limit line has its legend entry; every figure overlays every run given.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["RunData", "draw", "render", "ALT", "plt_module", "to_png", "n_rows"]

UM = 1e6
MM = 1e3

ALT = {
    "path": "The load's path in the plane, reference against actual, and a zoom of each spec window",
    "joints": "Both joint angles against their references, and the joint tracking errors",
    "lift_hand": "The load's height and the hand's angle against their references, and their errors",
    "abs_error": "Absolute error of the load over the run on a log scale, with zooms on the spec windows",
    "line_error": "Line error of the load against its spec limits",
    "commands": "Each motor's amplifier command with the amplifier limits, and which motor the amplifier served",
    "estimation": "Estimation error of the estimated angles and velocities, and the estimated disturbance states",
    "step_times": "Distribution of the controller's step times against the sample period",
    "history": "Objective of every trial against the trial number, with the best so far and the pass line",
    "importances": "Importance of each searched parameter for the objective",
}


@dataclass
class RunData:
    """One run as the figures see it: a label, its summary, its time series and controller table.

    Each table is a DataFrame or a mapping of column name to array (what
    :func:`cosim.results.reading.read_columns` gives); the figures draw from the arrays either way.
    """

    label: str
    summary: dict
    ts: pd.DataFrame | dict
    ctrl: pd.DataFrame | dict | None = None


def _columns(table) -> dict | None:
    """A table as its columns (name -> numpy array): a DataFrame's without copying, a mapping's as given."""
    if table is None:
        return None
    if hasattr(table, "columns"):  # a DataFrame
        return {c: table[c].to_numpy() for c in table.columns}
    return {c: np.asarray(v) for c, v in table.items()}


def n_rows(table) -> int:
    """The rows of a table (a DataFrame or a mapping of columns)."""
    if table is None:
        return 0
    if hasattr(table, "columns"):
        return len(table)
    return len(next(iter(table.values()))) if table else 0


def _as_runs(runs) -> list[RunData]:
    out = []
    for r in runs:
        r = r if isinstance(r, RunData) else RunData(*r)
        out.append(RunData(r.label, r.summary, _columns(r.ts), _columns(r.ctrl)))
    return out


def plt_module():
    import matplotlib

    from ..progress import in_notebook

    if not in_notebook():  # headless everywhere else; a notebook keeps its inline backend to show them
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def to_png(fig) -> bytes:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt_module().close(fig)
    return buf.getvalue()


def _env(t, y, n_max: int = 1500):
    """At most ``2 n_max`` points that draw like all of them: the min and max of each of ``n_max``
    buckets (in time order), so peaks and chatter envelopes survive; short series pass unchanged."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    n = len(t)
    if n <= 2 * n_max:
        return t, y
    per = n // n_max
    m = per * n_max
    yb = y[:m].reshape(n_max, per)
    tb = t[:m].reshape(n_max, per)
    nan = np.isnan(yb)
    i_lo = np.where(nan, np.inf, yb).argmin(axis=1)  # an all-NaN bucket stays a gap
    i_hi = np.where(nan, -np.inf, yb).argmax(axis=1)
    first = np.minimum(i_lo, i_hi)
    second = np.maximum(i_lo, i_hi)
    rows = np.arange(n_max)
    tt = np.stack([tb[rows, first], tb[rows, second]], axis=1).ravel()
    yy = np.stack([yb[rows, first], yb[rows, second]], axis=1).ravel()
    return np.concatenate([tt, t[m:]]), np.concatenate([yy, y[m:]])


def _windows(summary: dict) -> list[tuple[str, list[float], float]]:
    return [(s["name"], s["window"], s["limit"]) for s in summary["specs"] if s["signal"] == "e_abs" and s["window"]]


def _label(ax, xlabel: str, ylabel: str, title: str) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)


def _colours(n: int) -> list:
    return [f"C{i % 10}" for i in range(n)]


# -- the figures ---------------------------------------------------------------------------------------
def path_fig(runs: list[RunData]):
    from matplotlib.ticker import MaxNLocator

    plt = plt_module()
    windows = _windows(runs[0].summary)
    fig = plt.figure(figsize=(10, 4.2))
    n = 1 + len(windows)
    grid = fig.add_gridspec(1, n, left=0.08, right=0.96, top=0.86, bottom=0.14, wspace=0.5)
    ax = fig.add_subplot(grid[0, 0])
    ref = runs[0].ts
    ax.plot(ref["x_load_ref"] * MM, ref["y_load_ref"] * MM, "k--", lw=1.0, label="reference")
    for c, r in zip(_colours(len(runs)), runs, strict=True):
        ax.plot(r.ts["x_load"] * MM, r.ts["y_load"] * MM, color=c, lw=0.8, label=r.label)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title("Load path")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    for k, (name, (a, b), lim) in enumerate(windows):
        axz = fig.add_subplot(grid[0, k + 1])
        for c, r in zip(_colours(len(runs)), runs, strict=True):
            m = (r.ts["t"] >= a) & (r.ts["t"] <= b)
            dx = (r.ts["x_load"][m] - r.ts["x_load_ref"][m]) * UM
            dy = (r.ts["y_load"][m] - r.ts["y_load_ref"][m]) * UM
            axz.plot(dx, dy, color=c, lw=0.8)
        phi = np.linspace(0, 2 * np.pi, 200)
        axz.plot(lim * UM * np.cos(phi), lim * UM * np.sin(phi), "r--", lw=1, label=f"spec {lim * UM:g} um")
        axz.plot([0], [0], "k+", label="reference point")
        axz.set_aspect("equal", adjustable="datalim")
        axz.xaxis.set_major_locator(MaxNLocator(5))
        axz.yaxis.set_major_locator(MaxNLocator(5))
        axz.set_title(f"{name}\n[{a:g}, {b:g}] s", fontsize=9)
        axz.set_xlabel("dx [um]")
        axz.set_ylabel("dy [um]")
        axz.grid(True, alpha=0.3)
        axz.legend(loc="upper right", fontsize=7)
    fig.suptitle("Where the load went (zooms: deviation from the reference point in each window)", fontsize=10)
    return fig


def _tracking_fig(runs: list[RunData], axes_rows) -> object:
    """Two axes side by side, each a signal against its reference (top) and its error (bottom).

    ``axes_rows``: per column ``(name, scale, ylabel, title, error(ts), error_ylabel, error_title)``; the
    reference is the first run's ``<name>_ref``.
    """
    plt = plt_module()
    # one legend for the four axes, below them: a comparison's labels are longer than an axis is wide
    extra = 0.2 * (len(runs) + 1)  # inches of legend, a row per entry
    height = 6 + extra
    fig, axes = plt.subplots(2, 2, figsize=(10, height), sharex=True)
    fig.subplots_adjust(left=0.09, right=0.98, top=1 - 0.48 / height, bottom=(0.6 + extra) / height, hspace=0.3,
                        wspace=0.3)  # fmt: skip
    ref = runs[0].ts
    for j, (name, scale, ylabel, title, error, eylabel, etitle) in enumerate(axes_rows):
        ax = axes[0, j]
        ax.plot(*_env(ref["t"], scale(ref[f"{name}_ref"])), "k--", lw=1.0, label="reference")
        for c, r in zip(_colours(len(runs)), runs, strict=True):
            ax.plot(*_env(r.ts["t"], scale(r.ts[name])), color=c, lw=0.8, label=r.label)
            axes[1, j].plot(*_env(r.ts["t"], error(r.ts)), color=c, lw=0.7, label=r.label)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        axes[1, j].set_ylabel(eylabel)
        axes[1, j].set_title(etitle)
        axes[1, j].set_xlabel("t [s]")
        axes[1, j].grid(True, alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", fontsize=7, frameon=False, ncol=1,
               bbox_to_anchor=(0.5, 0.005))  # fmt: skip
    return fig


def joints_fig(runs: list[RunData]):
    return _tracking_fig(runs, [
        (name, np.degrees, f"{name} [deg]", f"joint {j + 1}: angle",
         lambda ts, n=name: (ts[n] - ts[f"{n}_ref"]) * UM, f"{name} - {name}* [urad]", f"joint {j + 1}: tracking error")
        for j, name in enumerate(("theta1", "theta2"))
    ])  # fmt: skip


def lift_hand_fig(runs: list[RunData]):
    """The four-axis arm's other two axes: the load's height and the hand's angle against their references."""
    return _tracking_fig(runs, [
        ("z_load", lambda v: v * 1e3, "z_load [mm]", "the load's height",
         lambda ts: ts["e_z"] * UM, "e_z [um]", "the load's height: error"),
        ("hand_angle", lambda v: v * (180 / np.pi), "hand_angle [deg]", "the hand's angle",
         lambda ts: ts["e_hand"] * 1e3, "e_hand [mrad]", "the hand's angle: error"),
    ])  # fmt: skip


def abs_error_fig(runs: list[RunData]):
    plt = plt_module()
    windows = _windows(runs[0].summary)
    ncol = max(1, len(windows))
    # fixed margins, not constrained_layout: the layout solver took most of the rendering time
    fig = plt.figure(figsize=(10, 6.5))
    grid = fig.add_gridspec(2, ncol, left=0.09, right=0.98, top=0.94, bottom=0.09, hspace=0.4, wspace=0.3)
    ax = fig.add_subplot(grid[0, :])
    for c, r in zip(_colours(len(runs)), runs, strict=True):
        ax.plot(*_env(r.ts["t"], r.ts["e_abs"] * UM), color=c, lw=0.8, label=r.label)
    for i, (_, (a, b), _lim) in enumerate(windows):
        ax.axvspan(a, b, color="0.9", zorder=0, label="spec windows" if i == 0 else None)
    ax.set_yscale("log")
    ax.set_ylim(bottom=1e-3)  # the exact start (e = 0) would stretch the log axis
    ax.set_xlabel("t [s]")
    ax.set_ylabel("absolute error [um]")
    ax.set_title("Absolute error of the load")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)  # where it covers the least of the curves
    for k, (name, (a, b), lim) in enumerate(windows):
        axz = fig.add_subplot(grid[1, k])
        top = lim * UM
        for c, r in zip(_colours(len(runs)), runs, strict=True):
            m = (r.ts["t"] >= a) & (r.ts["t"] <= b)
            axz.plot(*_env(r.ts["t"][m], r.ts["e_abs"][m] * UM), color=c, lw=0.8)
            if m.any():
                top = max(top, float(r.ts["e_abs"][m].max() * UM))
        axz.axhline(lim * UM, color="r", ls="--", lw=1, label=f"spec {lim * UM:g} um")
        axz.set_ylim(0, 1.1 * top)
        axz.set_xlim(a, b)
        axz.set_title(f"zoom: {name} [{a:g}, {b:g}] s", fontsize=9)
        axz.set_xlabel("t [s]")
        axz.set_ylabel("absolute error [um]")
        axz.grid(True, alpha=0.3)
        axz.legend(loc="upper right", fontsize=7)
    return fig


def line_error_fig(runs: list[RunData]):
    plt = plt_module()
    fig, ax = plt.subplots(figsize=(10, 3.6))
    fig.subplots_adjust(left=0.1, right=0.98, top=0.88, bottom=0.16)
    for c, r in zip(_colours(len(runs)), runs, strict=True):
        ax.plot(*_env(r.ts["t"], r.ts["e_line"] * MM), color=c, lw=0.8, label=r.label)
    lims = [s["limit"] for s in runs[0].summary["specs"] if s["signal"] == "e_line"]
    peak = max(float(np.nanmax(np.abs(r.ts["e_line"]))) if n_rows(r.ts) else 0.0 for r in runs) * MM
    span = 1.2 * max(peak, 1e-6)
    for lim in lims:
        on_scale = lim * MM <= span
        label = f"spec +-{lim * MM:g} mm" + ("" if on_scale else f" (off scale: peak {peak:.3g} mm)")
        if on_scale:
            ax.axhline(lim * MM, color="r", ls="--", lw=1, label=label)
            ax.axhline(-lim * MM, color="r", ls="--", lw=1)
        else:
            ax.plot([], [], color="r", ls="--", lw=1, label=label)  # a legend entry for the line beyond the axis
    ax.set_ylim(-span, span)
    _label(ax, "t [s]", "line error [mm]", "Line error of the load")
    return fig


def _limits(r: RunData) -> tuple[float, float] | None:
    lim = (r.summary.get("run") or {}).get("u_limits_v")
    return tuple(lim) if lim else None


def _pattern_labels(r: RunData) -> list[str] | None:
    """Per pattern of the run's wiring, the motors it serves ("1", "2"; "1+3"), or ``None`` with one pattern."""
    amps = (r.summary.get("run") or {}).get("amplifiers")
    if not amps:
        return None
    from controller.topology import Topology

    t = Topology.of(amps, sum(len(a) for a in amps))
    if not t.shares:
        return None
    return ["+".join(str(m) for m in sorted(t.serving(p))) for p in range(t.n_pat)]


def commands_fig(runs: list[RunData]):
    plt = plt_module()
    from .metrics import input_columns

    inputs = input_columns(runs[0].ts)
    K = len(inputs)
    fig, axes = plt.subplots(K + 1, 1, figsize=(10, 2.6 * K + 2.6), gridspec_kw={"height_ratios": [3] * K + [1.6]})
    fig.subplots_adjust(left=0.09, right=0.98, top=0.95, bottom=0.08, hspace=0.55)
    colours = _colours(len(runs))
    peak = max(float(np.nanmax(np.abs([r.ts[u] for u in inputs]))) if n_rows(r.ts) else 0.0 for r in runs)
    limits = _limits(runs[0])
    for k, u in enumerate(inputs):
        ax = axes[k]
        for c, r in zip(colours, runs, strict=True):
            ax.plot(*_env(r.ts["t"], r.ts[u]), color=c, lw=0.6, label=r.label)
        span = 1.15 * max(peak, 1e-3)
        if limits:
            lo, hi = limits
            on = max(abs(lo), abs(hi)) <= span
            label = f"amplifier limits {lo:g} / {hi:g} V" + ("" if on else " (off scale)")
            if on:
                ax.axhline(hi, color="r", ls="--", lw=1, label=label)
                ax.axhline(lo, color="r", ls="--", lw=1)
            else:
                ax.plot([], [], color="r", ls="--", lw=1, label=label)
        ax.set_ylim(-span, span)
        ax.set_ylabel(f"{u} [V]")
        ax.set_title(f"amplifier command to motor {k + 1}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    ax = axes[K]
    t0 = float(runs[0].ts["t"][n_rows(runs[0].ts) // 3]) if n_rows(runs[0].ts) else 0.0
    labels = _pattern_labels(runs[0])
    shown = False
    if labels is not None:
        gap = len(labels) + 0.5
        for i, (c, r) in enumerate(zip(colours, runs, strict=True)):
            m = (r.ts["t"] >= t0) & (r.ts["t"] <= t0 + 0.02)
            if "pattern" in r.ts and np.isfinite(r.ts["pattern"][m]).any():
                ax.step(r.ts["t"][m], r.ts["pattern"][m] + gap * i, where="post", color=c, lw=0.9, label=r.label)
                shown = True
    if shown:
        ticks = [p + gap * i for i in range(len(runs)) for p in range(len(labels))]
        ax.set_yticks(ticks, [f"motors {lab}" for lab in labels] * len(runs), fontsize=7)
        ax.set_title(f"served motors (the service pattern), 20 ms from t = {t0:.3f} s", fontsize=9)
    else:
        ax.text(0.5, 0.5, "one amplifier per motor: every motor served", ha="center", va="center",
                transform=ax.transAxes)  # fmt: skip
        ax.set_yticks([])
        ax.set_title("served motors", fontsize=9)
    ax.set_xlabel("t [s]")
    return fig


STATE_LABELS = ("theta1", "theta2", "theta_m1", "theta_m2", "dtheta1", "dtheta2", "dtheta_m1", "dtheta_m2")


def _state_labels(r: RunData) -> tuple[str, ...]:
    """The estimated states' names, by how many the controller table holds (8: the two-axis arm; 16: four-axis)."""
    n = sum(1 for c in r.ctrl if c.startswith("xhat_"))
    if n == 16:
        from fmu_plant.model.scara4 import STATE_NAMES

        return STATE_NAMES
    return STATE_LABELS


def _has_estimates(r: RunData) -> bool:
    return r.ctrl is not None and "xhat_0" in r.ctrl and n_rows(r.ctrl) > 0


def estimation_fig(runs: list[RunData]):
    from .metrics import sample_rows

    plt = plt_module()
    runs = [r for r in runs if _has_estimates(r)]
    fig, axes = plt.subplots(3, 2, figsize=(10, 8.5), sharex=True)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.93, bottom=0.07, hspace=0.42, wspace=0.3)
    K = len(_state_labels(runs[0])) // 4 if runs else 2
    joint = "arm angle error [urad]" if K == 2 else "joint error [urad; um for z]"
    joint_rate = "arm rate error [mrad/s]" if K == 2 else "joint rate error [mrad/s; mm/s for z]"
    panels = [
        (axes[0, 0], range(0, K), 1e6, joint),
        (axes[0, 1], range(K, 2 * K), 1e3, "motor angle error [mrad]"),
        (axes[1, 0], range(2 * K, 3 * K), 1e3, joint_rate),
        (axes[1, 1], range(3 * K, 4 * K), 1.0, "motor rate error [rad/s]"),
    ]
    styles = ("-", ":", "--", "-.")
    for c, r in zip(_colours(len(runs)), runs, strict=True):
        labels = _state_labels(r)
        t = r.ctrl["t"]
        rows = sample_rows(r.ts, t)
        for ax, idx, scale, ylabel in panels:
            for s, i in zip(styles, idx, strict=False):
                if f"xhat_{i}" not in r.ctrl:
                    continue
                err = (r.ctrl[f"xhat_{i}"] - r.ts[labels[i]][rows]) * scale
                ax.plot(*_env(t, err), color=c, ls=s, lw=0.7, label=f"{labels[i]} ({r.label})")
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize=6)
        for s, i in zip(styles, range(K), strict=False):
            if f"dist_{i}" in r.ctrl:
                axes[2, 0].plot(t, r.ctrl[f"dist_{i}"] * 1e3, color=c, ls=s, lw=0.7, label=f"d{i + 1} ({r.label})")
            if f"friction_{i}" in r.ctrl:
                label = f"F_c{i + 1} ({r.label})"
                axes[2, 1].plot(t, r.ctrl[f"friction_{i}"] * 1e3, color=c, ls=s, lw=0.7, label=label)
        if "payload" in r.ctrl:
            ax2 = axes[2, 1]
            ax2.plot(t, r.ctrl["payload"] * 1e3, color=c, ls="-.", lw=0.7, label=f"M_L [g] ({r.label})")
    axes[2, 0].set_ylabel("disturbance torque [mN m]")
    axes[2, 0].set_title("estimated disturbances (no true value)", fontsize=9)
    axes[2, 1].set_title("estimated friction [mN m] and payload [g]", fontsize=9)
    for ax in axes[2]:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        if ax.get_lines():
            ax.legend(loc="upper right", fontsize=6)
        else:
            ax.text(0.5, 0.5, "not estimated in this run", ha="center", va="center", transform=ax.transAxes)
    fig.suptitle("Estimation error (estimate - true state, at the controller samples)", fontsize=10)
    return fig


def _has_steps(r: RunData) -> bool:
    return r.ctrl is not None and "step_time_s" in r.ctrl and n_rows(r.ctrl) > 0


def step_times_fig(runs: list[RunData]):
    plt = plt_module()
    runs = [r for r in runs if _has_steps(r)]
    fig, ax = plt.subplots(figsize=(10, 3.8))
    fig.subplots_adjust(left=0.09, right=0.98, top=0.88, bottom=0.16)
    rate = (runs[0].summary.get("run") or {}).get("rate_hz")
    period_us = 1e6 / rate if rate else None
    top = max(float(r.ctrl["step_time_s"].max()) * 1e6 for r in runs)
    hi = max(top, period_us or 0.0) * 1.1
    bins = np.linspace(0.0, hi, 80)
    for c, r in zip(_colours(len(runs)), runs, strict=True):
        us = r.ctrl["step_time_s"] * 1e6
        p99 = float(np.percentile(us, 99))
        ax.hist(us, bins=bins, histtype="step", color=c, lw=1.0, label=f"{r.label}: p99 {p99:.0f} us")
    if period_us:
        ax.axvline(period_us, color="r", ls="--", lw=1, label=f"deadline (sample period) {period_us:g} us")
    ax.set_yscale("log")
    _label(ax, "controller step time [us]", "steps", "Controller step times (compute per sample)")
    return fig


DRAW = {
    "path": path_fig,
    "joints": joints_fig,
    "lift_hand": lift_hand_fig,
    "abs_error": abs_error_fig,
    "line_error": line_error_fig,
    "commands": commands_fig,
    "estimation": estimation_fig,
    "step_times": step_times_fig,
}


def names_for(runs) -> list[str]:
    """The figures these runs have data for, in report order."""
    runs = _as_runs(runs)
    if not runs or not any(n_rows(r.ts) for r in runs):
        return []
    out = ["path", "joints", "abs_error", "line_error", "commands"]
    if all("e_z" in r.ts for r in runs):
        out.insert(2, "lift_hand")
    if any(_has_estimates(r) for r in runs):
        out.append("estimation")
    if any(_has_steps(r) for r in runs):
        out.append("step_times")
    return out


def draw(name: str, runs):
    """One figure as a matplotlib ``Figure`` (the caller closes it)."""
    return DRAW[name](_as_runs(runs))


# the relative drawing time of each figure (measured on a 3 s two-axis run), to share them out evenly
COST = {"abs_error": 5.0, "estimation": 5.0, "joints": 3.0, "lift_hand": 3.0, "commands": 3.0, "path": 2.5,
        "step_times": 2.0, "line_error": 1.2}  # fmt: skip


def lanes(names: list[str], n: int) -> list[list[str]]:
    """``names`` shared among ``n`` processes, the costliest first to the least loaded (report order within each)."""
    groups: list[list[str]] = [[] for _ in range(max(1, min(n, len(names))))]
    load = [0.0] * len(groups)
    for name in sorted(names, key=lambda k: -COST.get(k, 3.0)):
        i = load.index(min(load))
        groups[i].append(name)
        load[i] += COST.get(name, 3.0)
    return [sorted(g, key=names.index) for g in groups]


def render(runs, parallel: bool = True) -> dict[str, bytes]:
    """Every figure these runs have data for, as PNG bytes (name -> bytes), in report order.

    ``parallel``: the figures are shared among one process more than there are processors, this one and
    forked children (matplotlib's drawing is single-threaded and took most of a run's reporting time; a
    process per figure spent more on forking and contention than it gained); a child that fails has its
    figures drawn here instead, so the result is the same either way.
    """
    runs = _as_runs(runs)
    names = names_for(runs)
    if not names:
        return {}
    plt_module()  # imported once here, inherited by every child: each importing it was most of their time
    groups = lanes(names, (os.cpu_count() or 1) + 1) if parallel else [names]
    children = [_fork_render(g, runs) for g in groups[1:]]
    out = {n: to_png(draw(n, runs)) for n in groups[0]}
    for pid, fd in children:
        out.update(_collect_render(pid, fd))
    return {n: out.get(n) or to_png(draw(n, runs)) for n in names}


def _fork_render(names: list[str], runs) -> tuple[int, int]:
    """Start drawing ``names`` in a forked child writing their PNGs to a pipe; ``(0, -1)`` if that cannot be done."""
    if not hasattr(os, "fork"):
        return 0, -1
    try:
        r, w = os.pipe()
        pid = os.fork()
    except OSError:
        return 0, -1
    if pid == 0:  # the child: draw, write, leave without running the parent's clean-up
        code = 1
        try:
            import pickle

            os.close(r)
            data = pickle.dumps({n: to_png(draw(n, runs)) for n in names})
            with os.fdopen(w, "wb") as fh:
                fh.write(data)
            code = 0
        finally:
            os._exit(code)
    os.close(w)
    return pid, r


def _collect_render(pid: int, fd: int) -> dict[str, bytes]:
    if pid <= 0:
        return {}
    import pickle

    with os.fdopen(fd, "rb") as fh:
        data = fh.read()
    _, status = os.waitpid(pid, 0)
    try:
        return pickle.loads(data) if status == 0 and data else {}  # a failed child: drawn here instead
    except Exception:  # a child killed mid-write leaves a truncated pickle
        return {}
