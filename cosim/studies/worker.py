"""What a worker process does with one run of a sweep or a study: run it into its directory, or say why not.

The parent process of a sweep or a study owns its table or its database; workers (local processes
or Dask tasks) only call :func:`run_one`.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from ..results.atomic import write_text
from ..scenario import parse_scenario

__all__ = ["run_one", "done_summary", "failed", "death_message"]


def run_one(data: dict, base_dir: str, run_dir: str, figures: bool = False) -> dict:
    """Run one resolved scenario into ``run_dir`` (in a worker process). Returns its summary.

    ``figures``: render the PNG figures now; otherwise ``cosim report RUN_DIR`` renders them later.
    """
    from ..results.run import write_results
    from ..runner import execute, prepare

    wall = time.perf_counter()
    scn = parse_scenario(data, file=run_dir)
    try:
        if scn.controller.model.identify or scn.controller.model.from_plant:  # identify this run's plant first
            from ..commissioning import commissioned

            scn._source = {"file": run_dir, "base_dir": base_dir}
            scn = commissioned(scn)
        ctx = prepare(scn, Path(base_dir), run_dir)
        rec = execute(ctx)
        summary = write_results(ctx, rec, Path(run_dir), wall, figures=figures)
        if rec.interrupted:  # the signal reached this run: the sweep stops too (its folder says interrupted)
            from ..errors import Interrupted

            raise Interrupted(rec.interrupted)
        return summary
    except Exception as exc:  # recorded in the table; the sweep goes on
        Path(run_dir).mkdir(parents=True, exist_ok=True)
        summary = {
            "name": scn.name,
            "status": "error",
            "passed": False,
            "error": f"{type(exc).__name__}: {exc}",
            "specs": [],
            "metrics": {},
            "timing": {"wall_s": time.perf_counter() - wall},
        }
        write_text(Path(run_dir) / "error.json", json.dumps(summary, indent=2))
        return summary


def done_summary(run_dir: Path, h: str) -> dict | None:
    """The summary of a completed run of the scenario with hash ``h`` in ``run_dir``, or None."""
    f = run_dir / "summary.json"
    if not f.is_file():
        return None
    try:
        s = json.loads(f.read_text())
    except json.JSONDecodeError:
        return None
    if s.get("status") == "completed" and s.get("provenance", {}).get("scenario_sha256") == h:
        return s
    return None


def failed(message: str) -> dict:
    return {"status": "error", "passed": False, "error": message, "specs": [], "metrics": {}, "timing": {}}


def death_message(run_dir: str | Path) -> str:
    """What killed the worker, if the run left a crash record behind; else a plain statement."""
    f = Path(run_dir) / "summary.json"
    try:
        s = json.loads(f.read_text())
        if s.get("error"):
            return str(s["error"])
    except (OSError, ValueError):
        pass
    return "the worker process running this run died (a crash outside the supervised plant loop)"
