"""Pivots of a sweep table (such as the paper's Table 2) and their heat maps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ..results.atomic import write_text, write_with

__all__ = ["write_pivot"]


def write_pivot(table: pd.DataFrame, spec: dict, out: Path, file: str = "<sweep>") -> pd.DataFrame:
    """``pivot: {index: KEY, columns: KEY, value: METRIC, scale: 1.0e7, name: table2}``."""
    for key in ("index", "columns", "value"):
        if key not in spec:
            raise InputError("required key is missing", file=file, key=f"pivot.{key}")
        if spec[key] not in table.columns:
            raise InputError(f"{spec[key]!r} is not a column of the sweep table", file=file, key=f"pivot.{key}")
    scale = float(spec.get("scale", 1.0))
    name = spec.get("name", "pivot")
    done = table[table["status"] == "completed"]
    piv = done.pivot_table(index=spec["index"], columns=spec["columns"], values=spec["value"], aggfunc="mean")
    piv = piv * scale
    write_with(out / f"{name}.csv", lambda f: piv.to_csv(f))
    lines = [
        f"| {spec['index']} \\ {spec['columns']} | " + " | ".join(str(c) for c in piv.columns) + " |",
        "|---|" + "---|" * len(piv.columns),
    ]
    for idx, row in piv.iterrows():
        lines.append(f"| {idx} | " + " | ".join("" if np.isnan(v) else f"{v:.3g}" for v in row) + " |")
    unit = f" (x {scale:g})" if scale != 1.0 else ""
    write_text(out / f"{name}.md", f"{spec['value']}{unit}\n\n" + "\n".join(lines) + "\n")
    _heatmap(piv, spec, out / f"{name}.png", unit)
    return piv


def _heatmap(piv: pd.DataFrame, spec: dict, path: Path, unit: str) -> None:
    from ..results.figures import plt_module

    plt = plt_module()

    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(piv.columns), 1.2 + 0.6 * len(piv.index)), constrained_layout=True)
    data = piv.to_numpy(dtype=float)
    im = ax.imshow(data, cmap="viridis_r", aspect="auto")
    ax.set_xticks(range(len(piv.columns)), [str(c) for c in piv.columns])
    ax.set_yticks(range(len(piv.index)), [str(i) for i in piv.index])
    ax.set_xlabel(spec["columns"])
    ax.set_ylabel(spec["index"])
    for i in range(data.shape[0]):
        for j in range(data.shape[1]):
            if np.isfinite(data[i, j]):
                ax.text(j, i, f"{data[i, j]:.3g}", ha="center", va="center", color="w", fontsize=8)
    fig.colorbar(im, ax=ax, label=f"{spec['value']}{unit}")
    write_with(path, lambda f: fig.savefig(f, dpi=110, format="png"))
    plt.close(fig)


def plot_sweep(table: pd.DataFrame, value: str = "abs_error_mean_m", x: str | None = None):
    """A matplotlib figure of ``value`` over the swept key ``x`` (default: the first numeric one), a line per
    variant (or per value of the other swept keys); a failed run is a cross at the bottom."""
    from ..results.figures import plt_module

    cols = list(table.columns)
    swept = cols[1 : cols.index("status")] if "status" in cols else []
    if value not in table.columns:
        raise InputError(f"expected a column of the sweep table ({', '.join(c for c in cols if c not in swept)}), "
                         f"got {value!r}", key="value")  # fmt: skip
    numeric = [k for k in swept if k not in ("variant", "draw") and pd.api.types.is_numeric_dtype(table[k])]
    if x is None:
        if not numeric:
            raise InputError("no numeric swept key to plot against: name one with x=", key="x")
        x = numeric[0]
    if x not in swept:
        raise InputError(f"expected a swept key ({', '.join(swept) or 'none'}), got {x!r}", key="x")
    groups = [k for k in swept if k != x and k != "draw"]
    plt = plt_module()
    fig, ax = plt.subplots(figsize=(8, 4.2), constrained_layout=True)
    for label, part in (table.groupby(groups, sort=False) if groups else [("", table)]):
        part = part.sort_values(x)
        name = ", ".join(f"{g}={v}" for g, v in zip(groups, label if isinstance(label, tuple) else (label,),
                                                      strict=False)) or value  # fmt: skip
        ax.plot(part[x], part[value], marker="o", ms=3, lw=1, label=name)
        bad = part[part["status"] != "completed"]
        if len(bad):
            ax.plot(bad[x], [0] * len(bad), "x", color="r")
    ax.set_xlabel(x)
    ax.set_ylabel(value)
    ax.grid(alpha=0.3)
    if groups:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the axes: no curve covered
    return fig
