"""Regression gate: ``cosim compare NEW_DIR BASELINE_DIR [--rtol R] [--atol A]``.

Every figure compared is an error or a count, so lower is better: a figure
regresses when ``new > baseline (1 + rtol) + atol``; a spec that passed in the
baseline and fails now is a regression whatever the tolerance. Timing is not
compared (it measures the machine, not the controller).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import InputError

__all__ = ["compare_dirs", "format_comparison", "scenario_differences", "flat_keys"]

METRICS = ("abs_error_mean_m", "abs_error_max_m", "line_error_max_m", "sharing_violations", "solver_fallbacks")


def _load(d: Path) -> dict:
    from .reading import read_json

    if not Path(d).is_dir():
        raise InputError("no such results directory" if not Path(d).exists() else "a file, not a results directory",
                         file=str(d))  # fmt: skip
    return read_json(Path(d) / "summary.json")


def compare_dirs(new: Path, base: Path, rtol: float = 0.05, atol: float = 1e-9) -> tuple[bool, list[dict]]:
    """``(regressed, rows)``: one row per compared figure."""
    for key, tol in (("--rtol", rtol), ("--atol", atol)):
        if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol >= 0):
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


def flat_keys(d, prefix: str = "") -> dict:
    """A nested mapping as ``{dotted.key: value}`` (list items as ``key.0``, ``key.1``, ...)."""
    out: dict = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(flat_keys(v, f"{prefix}{k}."))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out.update(flat_keys(v, f"{prefix}{i}."))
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
