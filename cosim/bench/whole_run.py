"""The whole ``cosim run`` of the main job, as a user meets it: one process from start to exit, and its parts.

A run's own clock (``timing.loop_s``) says nothing of the interpreter's start, the imports, the precompute,
the tables and the figures around the loop. This runs ``python -m cosim run`` in fresh processes (the caches
warm: one run first, not counted) and takes the median of each part over the repeats:

``process_s``
    The process from its start to its exit, as ``time`` would say.
``startup_imports_s``
    ``process_s`` less what the run's own clock saw: the interpreter, the imports before the run starts and
    the exit.
``precompute_s``, ``loop_s``, ``metrics_s``, ``files_s``, ``figures_s``
    The run's own parts (``summary.json``'s ``timing``): the reference and the MPC data, the co-simulation
    loop, the tables and the specs, writing the files, drawing the figures (0 unless ``--figures``).
``other_s``
    What the run's clock saw outside those parts (validation, the plant FMU's check and instantiation, the
    controller's set-up).
``first_report_html_s``, ``first_report_md_s``
    Without ``--figures``: the first ``cosim report`` of the run's folder, as a page (``--out report.html``)
    and as Markdown on stdout, each a fresh process that draws the seven figures (they are removed between
    the two).
"""

from __future__ import annotations

import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["bench_whole_run", "PARTS"]

PARTS = ("precompute_s", "loop_s", "metrics_s", "files_s", "figures_s")


def _one(scenario: Path, out: Path, figures: bool) -> dict:
    cmd = [sys.executable, "-m", "cosim", "run", str(scenario), "--quiet", "--out", str(out)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd + (["--figures"] if figures else []), capture_output=True, text=True)
    process_s = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise RuntimeError(f"cosim run exited {r.returncode}: {r.stderr.strip()[-500:]}")
    timing = json.loads((out / "summary.json").read_text())["timing"]
    parts = {k: float(timing.get(k) or 0.0) for k in PARTS}
    wall = float(timing["wall_s"])
    row = {"process_s": process_s, "startup_imports_s": process_s - wall, **parts,
           "other_s": max(0.0, wall - sum(parts.values()))}  # fmt: skip
    if not figures:
        row["first_report_html_s"] = _report(out, ["--out", str(out / "first_report.html")])
        shutil.rmtree(out / "figures")
        row["first_report_md_s"] = _report(out, [])
    return row


def _report(out: Path, args: list[str]) -> float:
    """One first ``cosim report`` of ``out`` (its figures not drawn yet), in a fresh process: seconds."""
    cmd = [sys.executable, "-m", "cosim", "report", str(out), *args]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0 or not (out / "figures").is_dir():
        raise RuntimeError(f"cosim report exited {r.returncode}: {r.stderr.strip()[-500:]}")
    return wall


def bench_whole_run(scenario: Path, repeat: int = 5, figures: bool = False) -> dict:
    """Medians (and the spread) of the whole process and its parts over ``repeat`` runs of ``scenario``."""
    with tempfile.TemporaryDirectory() as tmp:
        _one(scenario, Path(tmp) / "warm", figures)  # builds and caches, not counted
        rows = [_one(scenario, Path(tmp) / f"r{i}", figures) for i in range(repeat)]
    out = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    out["process_min_s"] = min(r["process_s"] for r in rows)
    out["process_max_s"] = max(r["process_s"] for r in rows)
    out["outside_loop_s"] = out["process_s"] - out["loop_s"]
    out["repeat"] = repeat
    out["scenario"] = scenario.stem
    out["figures"] = figures
    return out
