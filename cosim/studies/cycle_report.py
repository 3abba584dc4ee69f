"""The bill-of-materials view of a cycle study: amplifiers against the shortest cycle, and every wiring's row.

The figure puts each wiring of each variant (controller) at its number of amplifiers and its shortest cycle,
and joins the best wiring per amplifier count into a front: what one amplifier fewer costs in cycle time.
A wiring with no scale in the range that held is drawn above the others, hollow, at "none"; one that held
down to the range's fastest scale as a downward triangle (its cycle can be shorter still). The table beside
it has a row per wiring and a column per variant (its shortest cycle and what failed first below it), then
each amplifier's switch rate and the peak and RMS of its current at that cycle, the worst over the cases, the
rating they ask of the amplifier and the amplifiers (and their price) the wiring saves.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ..results.atomic import write_with

__all__ = ["front", "front_figure", "wiring_table", "write_front"]

FIGURE = "cycle_front.png"


def front(table: pd.DataFrame) -> pd.DataFrame:
    """Per variant and number of amplifiers, the wiring with the shortest cycle (ties: the first in the study).

    Columns ``variant, amplifiers, wiring, cycle_s``; an amplifier count whose wirings all had none in the range
    is left out.
    """
    held = _finished(table)
    held = held[held["cycle_s"].notna()]
    if held.empty:
        return pd.DataFrame(columns=["variant", "amplifiers", "wiring", "cycle_s"])
    best = held.loc[held.groupby(["variant", "amplifiers"], sort=True)["cycle_s"].idxmin()]
    return best[["variant", "amplifiers", "wiring", "cycle_s"]].reset_index(drop=True)


def front_figure(table: pd.DataFrame, title: str = ""):
    """The figure: a point per variant and wiring at (amplifiers, shortest cycle), the front joined per variant."""
    from ..results.figures import plt_module

    plt = plt_module()
    table = _finished(table)
    fig, ax = plt.subplots(figsize=(8, 4.6))
    variants = list(dict.fromkeys(table["variant"]))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    held = table["cycle_s"].dropna()
    top = float(held.max()) if len(held) else 1.0
    none_y = top * 1.12  # where "none in the range" sits, above every answer
    fr = front(table)
    floor_labelled = False
    for i, v in enumerate(variants):
        c = colours[i % len(colours)]
        rows = table[table["variant"] == v]
        dx = (i - (len(variants) - 1) / 2) * 0.08  # the variants side by side at each count
        ok = rows[rows["cycle_s"].notna() & rows["failed_at"].notna()]
        ax.scatter(ok["amplifiers"] + dx, ok["cycle_s"], color=c, s=28, alpha=0.7, zorder=3)
        floor = rows[rows["cycle_s"].notna() & rows["failed_at"].isna()]  # held to the range's fastest: a bound
        if len(floor):
            ax.scatter(floor["amplifiers"] + dx, floor["cycle_s"], color=c, marker="v", s=60, zorder=5,
                       label=None if floor_labelled else "held to the range's fastest (or shorter)")  # fmt: skip
            floor_labelled = True
        miss = rows[rows["cycle_s"].isna()]
        if len(miss):
            ax.scatter(miss["amplifiers"] + dx, [none_y] * len(miss), facecolors="none", edgecolors=c, s=40,
                       zorder=3)  # fmt: skip
        f = fr[fr["variant"] == v]
        if len(f):
            ax.plot(f["amplifiers"] + dx, f["cycle_s"], color=c, lw=1.6, zorder=4,
                    label=f"{v or 'the study'}: the best per count")  # fmt: skip
        else:  # nothing to join: the legend says so with the hollow marker it is drawn with
            ax.scatter([], [], facecolors="none", edgecolors=c, s=40, label=f"{v or 'the study'}: none in the range")
    if table["cycle_s"].isna().any():
        low = ax.get_ylim()[0]
        ax.set_ylim(low, none_y + 0.08 * (none_y - low))  # room for the row and its label
        ax.axhline(none_y, color="0.6", lw=0.6, ls=":")
        ax.annotate("none in the range", (ax.get_xlim()[0], none_y), xytext=(4, 7), textcoords="offset points",
                    fontsize=8, color="0.4")  # fmt: skip
    counts = sorted(set(table["amplifiers"]))
    ax.set_xticks(counts)
    ax.set_xlabel("amplifiers")
    ax.set_ylabel("shortest cycle [s]")
    ax.set_title(title or "Shortest cycle per wiring; the best per amplifier count joined")
    ax.grid(True, alpha=0.3)
    # below the axes, where it covers no point
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8, frameon=False)
    entries = len(ax.get_legend_handles_labels()[1])
    rows_of_legend = (entries + 1) // 2
    height = 4.2 + 0.2 * rows_of_legend  # the axes keep their size; the legend's rows below them add to it
    fig.set_size_inches(8, height)
    fig.subplots_adjust(left=0.11, right=0.97, top=1 - 0.35 / height, bottom=(0.62 + 0.2 * rows_of_legend) / height)
    return fig


def wiring_table(table: pd.DataFrame, variants: list[str] | None = None, amplifiers: bool = True) -> str:
    """A markdown table of every wiring: the shortest cycle per variant, what failed first below it, each
    amplifier's switch rate and peak and RMS current at that cycle (of the first variant that has one), the
    rating one amplifier type then needs (the largest peak and RMS of them) and the amplifiers the wiring saves
    against one per motor (with their price, if the study gave one).

    ``variants``: the columns to show (default all); ``amplifiers``: whether to add the amplifiers' columns."""
    variants = variants or list(dict.fromkeys(table["variant"]))
    wirings = list(dict.fromkeys(table["wiring"]))
    n_amp = int(table["amplifiers"].max()) if len(table) and amplifiers else 0
    head = ["wiring", "amplifiers"]
    for v in variants:
        head += [f"{v + ': ' if v else ''}shortest cycle", f"{v + ': ' if v else ''}fails first below it"]
    current = "amplifiers.i_peak_a.a1" in table  # a table written before the currents shows the volts
    head += [f"a{i}: switches / peak / RMS {'current' if current else 'output'}" for i in range(1, n_amp + 1)]
    if n_amp and current:
        head += ["amplifier rating (peak / RMS)", "amplifiers saved"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for w in sorted(wirings, key=lambda w: (len(json.loads(w)), w)):
        rows = table[table["wiring"] == w]
        cells = [_wiring(w), str(int(rows["amplifiers"].iloc[0]))]
        for v in variants:
            r = rows[rows["variant"] == v]
            if r.empty:
                cells += ["", ""]
                continue
            r = r.iloc[0]
            if not r.get("finished", True):
                cells += ["unfinished (interrupted)", ""]
                continue
            cells.append("none in the range" if pd.isna(r["cycle_s"]) else f"{r['cycle_s']:.3g} s")
            if not pd.isna(r["failed_at"]):
                cells.append(f"{r['fails_first']} (scale {r['failed_at']:.3g})")
            else:
                cells.append("" if pd.isna(r["cycle_s"]) else "held to the range's fastest")
        shown = rows[rows["variant"].isin(variants)]
        held = shown[shown["cycle_s"].notna()]
        first = (held if len(held) else shown).iloc[0]  # the figures at a held cycle: the first variant with one
        names, unit = (("i_peak_a", "i_rms_a"), "A") if current else (("u_peak_v", "u_rms_v"), "V")
        for i in range(1, n_amp + 1):
            vals = [first.get(f"amplifiers.{k}.a{i}") for k in ("switch_rate_hz", *names)]
            if any(x is None or pd.isna(x) for x in vals):
                cells.append("")
            else:
                cells.append(f"{vals[0]:.0f}/s, {vals[1]:.3g} {unit} / {vals[2]:.3g} {unit}")
        if n_amp and current:
            peak, rms = first.get("rating_peak_a"), first.get("rating_rms_a")
            known = not (peak is None or pd.isna(peak) or rms is None or pd.isna(rms))
            cells.append(f"{peak:.3g} A / {rms:.3g} A" if known and not pd.isna(first["cycle_s"]) else "")
            saved, cost = int(first["amplifiers_saved"]), first.get("saved_cost")
            motors = saved + int(first["amplifiers"])
            has_cost = cost is not None and not pd.isna(cost)
            cells.append(f"{saved} of {motors}" + (f" ({cost:,.0f})" if has_cost and saved else ""))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _finished(table: pd.DataFrame) -> pd.DataFrame:
    """The searches that reached their answer (an interrupted study's others are left out of the figure)."""
    return table[table["finished"].astype(bool)] if "finished" in table else table


def _wiring(w: str) -> str:
    """``[[1, 2], [3], [4]]`` as ``(1, 2) (3) (4)``: one bracket per amplifier, its motors inside."""
    return " ".join("(" + ", ".join(str(m) for m in amp) + ")" for amp in json.loads(w))


def write_front(table: pd.DataFrame, out: Path, title: str = "") -> Path | None:
    """Draw the figure into ``out/cycle_front.png`` (None when no wiring has a row)."""
    if table.empty:
        return None
    from ..results.figures import to_png

    data = to_png(front_figure(table, title))
    return write_with(out / FIGURE, lambda f: f.write_bytes(data))
