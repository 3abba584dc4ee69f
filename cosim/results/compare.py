"""Regression gate: ``cosim compare NEW_DIR BASELINE_DIR [--rtol R] [--atol A]``.

Every figure compared is an error or a count, so lower is better: a figure
regresses when ``new > baseline (1 + rtol) + atol``; a spec that passed in the
baseline and fails now is a regression whatever the tolerance. Timing is not
compared (it measures the machine, not the controller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError

__all__ = ["Comparison", "compare", "compare_dirs", "format_comparison", "scenario_differences", "flat_keys"]

METRICS = ("abs_error_mean_m", "abs_error_max_m", "line_error_max_m", "sharing_violations", "solver_fallbacks")


def _load(d: Path) -> dict:
    from .reading import read_json

    if not Path(d).is_dir():
        raise InputError("no such results directory" if not Path(d).exists() else "a file, not a results directory",
                         file=str(d))  # fmt: skip
    if not (Path(d) / "summary.json").exists() and (Path(d) / "sweep.csv").is_file():
        raise InputError("a sweep's folder, not a run's: compare two of its runs (the folders in it), or read "
                         "its table (sweep.csv)", file=str(d))  # fmt: skip
    return read_json(Path(d) / "summary.json")


@dataclass
class Comparison:
    """Two runs compared: the verdict, one row per figure, and the scenario keys in which they differ.

    Attributes
    ----------
    regressed : bool
        A figure is worse than ``baseline (1 + rtol) + atol``, or a spec that passed now fails.
    rows : list of dict
        ``figure``, ``unit``, ``baseline``, ``new``, ``change`` and ``verdict`` of each compared figure.
    differences : list of tuple
        ``(key, baseline, new)`` for each resolved-scenario key that differs.
    beyond_overrides : list of str
        Those of the differing keys that neither run's overrides account for.
    """

    new: Path
    baseline: Path
    rtol: float
    atol: float
    regressed: bool
    rows: list[dict] = field(default_factory=list)
    differences: list[tuple] = field(default_factory=list)
    beyond_overrides: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        text = format_comparison(self.rows)
        if self.differences:
            shown = ", ".join(f"{k} ({a!r} -> {b!r})" for k, a, b in self.differences[:8])
            more = f" and {len(self.differences) - 8} more" if len(self.differences) > 8 else ""
            text += f"scenario keys that differ (baseline -> new): {shown}{more}\n"
        if self.beyond_overrides:
            b = self.beyond_overrides
            listed = ", ".join(b[:5]) + (", ..." if len(b) > 5 else "")
            text += (f"warning: the runs differ beyond their overrides ({listed}): they are not one scenario with "
                     "other settings\n")  # fmt: skip
        verdict = "REGRESSION" if self.regressed else "no regression"
        return text + f"{verdict} (rtol {self.rtol:g}, atol {self.atol:g} in SI units)\n"


def compare(new: Path, baseline: Path, rtol: float = 0.05, atol: float = 1e-9) -> Comparison:
    """The regression gate of ``cosim compare`` on two results folders."""
    regressed, rows = compare_dirs(Path(new), Path(baseline), rtol, atol)
    diffs, beyond = scenario_differences(Path(new), Path(baseline))
    return Comparison(Path(new), Path(baseline), rtol, atol, regressed, rows, diffs, beyond)


def compare_dirs(new: Path, base: Path, rtol: float = 0.05, atol: float = 1e-9) -> tuple[bool, list[dict]]:
    """``(regressed, rows)``: one row per compared figure."""
    for key, tol in (("--rtol", rtol), ("--atol", atol)):
        if isinstance(tol, bool) or not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol >= 0):
            raise InputError(f"expected a finite number >= 0, got {tol!r}", key=key)
    n, b = _load(new), _load(base)
    rows = []
    if b.get("status") == "completed" and n.get("status") != "completed":
        rows.append(
            {
                "figure": "status",
                "unit": "",
                "baseline": b["status"],
                "new": n["status"],
                "change": "",
                "verdict": "REGRESSION",
            }
        )
    bspecs = {s["name"]: s for s in b.get("specs", [])}
    for s in n.get("specs", []):
        old = bspecs.get(s["name"])
        if old is None or old["value"] is None or s["value"] is None:
            continue
        rows.append(
            _row(
                f"spec {s['name']}", old["value"], s["value"], rtol, atol, broke=bool(old["passed"]) and not s["passed"]
            )
        )
    for m in METRICS:
        if m in b.get("metrics", {}) and m in n.get("metrics", {}) and b["metrics"][m] is not None:
            rows.append(_row(m, b["metrics"][m], n["metrics"][m], rtol, atol))
    return any(r["verdict"] == "REGRESSION" for r in rows), rows


def _unit(figure: str) -> str:
    if figure.startswith("spec ") or figure.endswith("_m"):
        return "m"
    return "count" if figure in ("sharing_violations", "solver_fallbacks", "switches") else ""


def flat_keys(d, prefix: str = "", values: bool = False) -> dict:
    """A nested mapping as ``{dotted.key: value}`` (list items as ``key.0``, ``key.1``, ...).

    ``values``: a list with no mapping in it (a wiring, an offset per encoder) stays one value, as a person
    reads it; lists of mappings (specs, segments) are still walked into."""
    out: dict = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(flat_keys(v, f"{prefix}{k}.", values))
    elif isinstance(d, list) and not (values and not any(isinstance(v, dict) for v in d)):
        for i, v in enumerate(d):
            out.update(flat_keys(v, f"{prefix}{i}.", values))
    else:
        out[prefix[:-1]] = d
    return out


def scenario_differences(new: Path, base: Path) -> tuple[list[tuple[str, object, object]], list[str]]:
    """The resolved-scenario keys in which two runs differ, ``(key, baseline, new)``, and those of them
    that neither run's overrides account for (then they are not one scenario with other settings)."""
    from .reading import read_resolved

    def resolved(d: Path) -> dict:
        return flat_keys(read_resolved(d))

    a, b = resolved(base), resolved(new)
    diffs = [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    overridden: set[str] = set()
    for d in (new, base):
        for k in (_load(d).get("source") or {}).get("overrides") or {}:
            overridden.add(k)
    beyond = [
        k
        for k, _, _ in diffs
        if k != "name" and not any(k == o or k.startswith(o + ".") or o.startswith(k + ".") for o in overridden)
    ]
    return diffs, beyond


def _row(name, old, new, rtol, atol, broke=False):
    change = "" if old == 0 else f"{(new - old) / abs(old) * 100:+.1f}%"
    if broke or new > old * (1 + rtol) + atol:
        verdict = "REGRESSION"
    elif new < old * (1 - rtol) - atol:
        verdict = "improved"
    else:
        verdict = "ok"
    if broke:
        verdict += " (spec now fails)"
    return {"figure": name, "unit": _unit(name), "baseline": old, "new": new, "change": change, "verdict": verdict}


def format_comparison(rows: list[dict]) -> str:
    def f(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    lines = ["| figure | unit | baseline | new | change | verdict |", "|---|---|---|---|---|---|"]
    lines += [
        f"| {r['figure']} | {r.get('unit', '')} | {f(r['baseline'])} | {f(r['new'])} | {r['change']} | {r['verdict']} |"
        for r in rows
    ]
    return "\n".join(lines) + "\n"
