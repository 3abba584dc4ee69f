"""What the sweep-figure scripts share: their command line, the sweep's table, pyplot, and the saved PNG."""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def read_sweep(doc: str, default_png: str) -> tuple[argparse.Namespace, pd.DataFrame]:
    """``(args, table)``: the arguments ``SWEEP_DIR [--out PNG]`` (default ``docs/figures/<default_png>``) and
    the sweep's ``sweep.parquet``."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("sweep_dir", type=Path)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures" / default_png)
    a = ap.parse_args()
    return a, pd.read_parquet(a.sweep_dir / "sweep.parquet")


def pyplot():
    """matplotlib's pyplot on the file-only backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, out: Path) -> int:
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0
