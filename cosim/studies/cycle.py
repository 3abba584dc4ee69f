"""The shortest cycle per wiring (``cosim cycle``): how fast a machine can run on each wiring of its motors.

For every variant (a controller) and every wiring of ``controller.amplifiers``, the study searches
``trajectory.time_scale`` from the slowest scale of its range downwards: a coarse grid, then bisection between
the last scale that held and the first that did not, until the bracket is within ``tolerance`` of the scale held.
A scale *holds* when every case (encoder zero offsets drawn independently per encoder, times payloads) holds every
spec; it fails as soon as one case fails (cases run in batches of the workers, a batch with a failure ends the
scale). The answer is the shortest scale from which every scale evaluated up to the slowest held: the verdict
need not be monotonic in the cycle time (a faster scale may pass where a slower one failed), and this is the
cycle a machine builder can rely on. "None in the range" is an answer too: the slowest scale failed.

Every run has its own directory named by its resolved scenario's hash, as a sweep's: the search is
deterministic, so a second call walks the same scales and reuses every run it finds.
"""

from __future__ import annotations

import json
import os
from collections.abc import Generator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..budget import check_workers
from ..errors import InputError
from ..progress import progress_bar
from ..results.atomic import write_text, write_with
from ..scenario import parse_scenario, read_yaml
from ..scenario_files import apply_overrides
from .cycle_report import FIGURE, wiring_table, write_front
from .executor import RunExecutor
from .sweep import AMPLIFIERS, SweepRun, claim_folder, execute_runs, expand_spec, make_run, wirings_grid
from .worker import done_summary

__all__ = ["CycleSearch", "load_cycle", "run_cycle"]

TIME_SCALE = "trajectory.time_scale"


@dataclass
class CycleSearch:
    """One variant on one wiring: every scale evaluated (``verdicts``: scale -> held), the answer (``shortest``,
    None if the slowest failed), the spec that failed first at the scale just below it, and the runs it took."""

    variant: str
    wiring: list
    verdicts: dict[float, bool] = field(default_factory=dict)
    shortest: float | None = None
    failed_at: float | None = None
    fails_first: str | None = None
    runs: int = 0
    reused: int = 0
    amplifiers: dict[str, list] = field(default_factory=dict)  # at the shortest scale, the worst over its cases
    finished: bool = False  # False: interrupted before its answer (shortest then means nothing yet)


@dataclass
class CycleSpec:
    path: Path
    bases: list[SweepRun]  # one per variant: its resolved scenario before wiring, scale and case
    wirings: dict[str, list]  # per variant
    cases: dict[str, list[dict]]  # per variant: the dotted overrides of each case
    scales: Any  # the CycleScales
    workers: int | None
    amplifier: Any  # the CycleAmplifier: current per volt and price


def load_cycle(path: str | Path) -> CycleSpec:
    """The study file validated whole, every run of its slowest scale checked, before anything runs."""
    from .schema import parse_cycle_file

    path = Path(path)
    file = str(path)
    model = parse_cycle_file(read_yaml(path), file)
    sweep = {"base": model.base, "set": model.set, "variants": model.variants or {"": {}}}
    bases = expand_spec(sweep, path, file=file)
    wirings, cases = {}, {}
    for b in bases:
        name = b.labels.get("variant", "")
        w = model.wirings
        grid = wirings_grid({AMPLIFIERS: w}, b.data, file, "") if not isinstance(w, list) else {AMPLIFIERS: w}
        wirings[name] = grid[AMPLIFIERS]
        scn = parse_scenario(b.data, file=file)
        if scn.trajectory.kind != "segments":
            raise InputError("the cycle's time_scale needs a trajectory of kind segments", file=file, key="base")
        qs = scn.sensors.resolutions(scn.topology.K)
        # a controller that never reads the encoders runs the same at every offset: one set, not n copies of it
        n_sets = model.cases.offsets if _reads_encoders(scn) else 1
        cases[name] = [
            {"sensors.zero_offset_rad": offsets, "plant.parameters.M_L": float(p)}
            for offsets in _offset_sets(qs, n_sets, model.cases.seed)
            for p in model.cases.payloads
        ]
        for wiring in wirings[name]:  # every wiring and case valid at the slowest scale: bad input before any run
            for case in cases[name][:1]:
                _run(b, wiring, model.scales.slowest, case, file, 0)
    return CycleSpec(path, bases, wirings, cases, model.scales, model.workers, model.amplifier)


def _reads_encoders(scn) -> bool:
    """Whether the controller's commands depend on the encoders (not the MPC on the plant's state, not open loop)."""
    c = scn.controller
    if c.kind == "open_loop":
        return False
    return not (c.kind == "mpc" and c.estimator is not None and c.estimator.kind == "full_state")


def _offset_sets(qs: list[float], n: int, seed: int) -> list[list[float]]:
    """``n`` sets of one zero offset per encoder, each uniform over that encoder's code (set d seeded [seed, d])."""
    return [[float(np.random.default_rng([seed, d]).uniform(0.0, q, size=len(qs))[i]) for i, q in enumerate(qs)]
            for d in range(n)]  # fmt: skip


def _run(base: SweepRun, wiring: list, scale: float, case: dict, file: str, index: int) -> SweepRun:
    point = {AMPLIFIERS: wiring, TIME_SCALE: float(scale), **case}
    where = f"{file} ({base.labels.get('variant') or 'run'}: {wiring} at {scale:g})"
    return make_run(base.data, point, {**base.labels, **point}, index, base.base_dir, file, where)


def _first_failure(summary: dict) -> str:
    if summary.get("status") != "completed":
        return f"{summary.get('status')}: {summary.get('error')}"
    bad = [s for s in summary.get("specs", []) if not s.get("skipped") and not s.get("passed")]
    if not bad:
        return "no spec judged"
    s = bad[0]
    return f"{s['name']} {s['value']:.4g} > {s['limit']:.4g}" if s.get("value") is not None else s["name"]


class _Evaluator:
    """Runs a scale's cases in batches of the workers, stopping at the first batch with a failure."""

    def __init__(self, out: Path, workers: int, scheduler: str | None, bar, executor=None) -> None:
        self.out, self.workers, self.scheduler, self.bar = out, workers, scheduler, bar
        self.executor = executor  # one pool (or Dask cluster) for every batch: not one started per batch
        self.count = 0

    def holds(self, search: CycleSearch, base: SweepRun, scale: float, cases: list[dict], file: str):
        """``(held, first failure or None, summaries)`` of ``scale``."""
        runs = [_run(base, search.wiring, scale, c, file, self.count + i) for i, c in enumerate(cases)]
        self.count += len(runs)
        by_index: dict[int, dict] = {}  # in case order, whichever finishes first: the failure named is the first case's
        for i in range(0, len(runs), self.workers):
            batch = runs[i : i + self.workers]
            todo = []
            for r in batch:
                done = done_summary(self.out / r.hash[:16], r.hash)
                if done is not None:
                    by_index[r.index] = done
                    search.reused += 1
                else:
                    todo.append(r)
            for run, summary in execute_runs(todo, self.out, self.workers, self.scheduler, executor=self.executor):
                by_index[run.index] = summary
                if self.bar is not None:
                    self.bar.update(1)
            search.runs += len(batch)
            summaries = [by_index[k] for k in sorted(by_index)]
            bad = [s for s in summaries if s.get("status") != "completed" or not s.get("passed")]
            if bad:
                return False, _first_failure(bad[0]), summaries
        return True, None, [by_index[k] for k in sorted(by_index)]


def _plan(search: CycleSearch, scales) -> Generator[float, tuple, None]:
    """One search as a generator: it yields the next scale to judge and is sent ``holds``'s verdict on it."""
    grid = np.linspace(scales.slowest, scales.fastest, scales.coarse)
    held_at, held_runs = None, []
    for s in grid:
        ok, why, summaries = yield float(s)
        search.verdicts[float(s)] = ok
        if not ok:
            search.failed_at, search.fails_first = float(s), why
            break
        held_at, held_runs = float(s), summaries
    if held_at is not None and search.failed_at is not None:
        lo, hi = search.failed_at, held_at  # lo failed, hi held
        while hi - lo > scales.tolerance * hi:
            mid = 0.5 * (lo + hi)
            ok, why, summaries = yield mid
            search.verdicts[mid] = ok
            if ok:
                hi, held_runs = mid, summaries
            else:
                lo, search.failed_at, search.fails_first = mid, mid, why
        held_at = hi
    search.shortest = held_at
    if held_runs:
        figs = [s.get("metrics", {}).get("amplifiers") or {} for s in held_runs]
        for name in ("switch_rate_hz", "u_peak_v", "u_rms_v"):
            cols = [f.get(name) or [] for f in figs]
            n = max((len(c) for c in cols), default=0)
            search.amplifiers[name] = [max((c[i] for c in cols if i < len(c) and c[i] is not None), default=None)
                                       for i in range(n)]  # fmt: skip
    search.finished = True


def _search_all(ev: _Evaluator, jobs: list[tuple[CycleSearch, SweepRun, list[dict]]], scales, file: str) -> None:
    """Every search in step, the slowest scale any of them waits for first, and at one scale the searches in
    study order (a variant's wirings one after another): the runs of one variant at one scale share their
    reference and MPC data (they do not depend on the wiring), and judged back to back they find them in the
    precompute cache, where one search after another would have evicted them (a four-axis entry is some
    200 MB). Each search judges the scales it would alone, so the answers do not depend on the order."""
    plans, pending = {}, {}
    for j, (search, _base, _cases) in enumerate(jobs):
        plans[j] = _plan(search, scales)
        pending[j] = next(plans[j])
    while pending:
        scale = max(pending.values())
        for j in sorted(k for k, v in pending.items() if v == scale):
            search, base, cases = jobs[j]
            verdict = ev.holds(search, base, scale, cases, file)
            try:
                pending[j] = plans[j].send(verdict)
            except StopIteration:
                del pending[j]


def run_cycle(path: str | Path, out: str | Path, workers: int | None = None, progress: bool = True,
              scheduler: str | None = None) -> tuple[pd.DataFrame, Path]:  # fmt: skip
    """Run (or resume) a cycle study. Returns ``(table, out_dir)``: a row per variant and wiring."""
    from ..results.lock import ResultsLock, check_out_dir

    workers = check_workers(workers)
    spec = load_cycle(path)
    workers = workers or spec.workers or max(1, os.cpu_count() or 1)
    out = check_out_dir(out)
    searches: list[CycleSearch] = []
    with ResultsLock(out, f"cosim cycle {path}"):
        claim_folder(out, Path(path), "cycle")
        bar = progress_bar(progress, None, "cycle", "run", 0)
        try:
            # one pool (or Dask cluster) serves every batch of every search
            with RunExecutor(workers, scheduler) as executor:
                ev = _Evaluator(out, workers, scheduler, bar, executor)
                jobs = []
                for base in spec.bases:
                    name = base.labels.get("variant", "")
                    for wiring in spec.wirings[name]:
                        search = CycleSearch(name, wiring)
                        searches.append(search)
                        jobs.append((search, base, spec.cases[name]))
                _search_all(ev, jobs, spec.scales, str(path))
        finally:
            if bar is not None:
                bar.close()
            table = _table(searches, spec)
            write_with(out / "cycle.parquet", lambda f: table.to_parquet(f, index=False))
            write_with(out / "cycle.csv", lambda f: table.to_csv(f, index=False))
            write_text(out / "cycle.md", _markdown(table, spec))
            if len(table):
                write_front(table, out, f"Shortest cycle: {spec.path.stem}")
    return table, out


def _table(searches: list[CycleSearch], spec: CycleSpec) -> pd.DataFrame:
    rows = []
    by_variant = {b.labels.get("variant", ""): b for b in spec.bases}
    for s in searches:
        cycle = None
        if s.shortest is not None:
            scn = parse_scenario(apply_overrides(by_variant[s.variant].data, {TIME_SCALE: s.shortest}))
            cycle = scn.trajectory.end_s
        nan = float("nan")  # numbers, NaN where there is none: a column of one type
        row = {"variant": s.variant, "wiring": json.dumps(s.wiring), "amplifiers": len(s.wiring),
               "shortest_scale": nan if s.shortest is None else s.shortest, "cycle_s": nan if cycle is None else cycle,
               "failed_at": nan if s.failed_at is None else s.failed_at, "fails_first": s.fails_first or "",
               "scales_held": json.dumps(sorted(k for k, v in s.verdicts.items() if v)),
               "scales_failed": json.dumps(sorted(k for k, v in s.verdicts.items() if not v)),
               "runs": s.runs, "reused": s.reused, "finished": s.finished}  # fmt: skip
        for name, vals in s.amplifiers.items():
            for i, v in enumerate(vals, 1):
                row[f"amplifiers.{name}.a{i}"] = v
        row.update(_rating(s, spec.amplifier))
        rows.append(row)
    return pd.DataFrame(rows)


def _rating(s: CycleSearch, amp) -> dict[str, float]:
    """Each amplifier's peak and RMS current at the answer (its command's, times the current per volt), the
    rating one amplifier type for the wiring needs (the largest of them), and what the wiring saves against one
    amplifier per motor (in amplifiers, and at ``amp.price`` each if given)."""
    nan = float("nan")
    out: dict[str, float] = {}
    for volts, amps, rating in (("u_peak_v", "i_peak_a", "rating_peak_a"), ("u_rms_v", "i_rms_a", "rating_rms_a")):
        vals = [nan if v is None else amp.a_per_v * v for v in s.amplifiers.get(volts) or []]
        for i, v in enumerate(vals, 1):
            out[f"amplifiers.{amps}.a{i}"] = v
        out[rating] = max(vals) if vals and not any(np.isnan(vals)) else nan
    saved = sum(len(a) for a in s.wiring) - len(s.wiring)
    out["amplifiers_saved"] = saved
    out["saved_cost"] = nan if amp.price is None else amp.price * saved
    return out


def _markdown(table: pd.DataFrame, spec: CycleSpec) -> str:
    sc = spec.scales
    counts = {name: len(c) for name, c in spec.cases.items()}
    most = max(counts.values(), default=0)
    fewer = sorted(n for n, c in counts.items() if c < most)
    n_cases = f"{most}" + (f" ({counts[fewer[0]]} for {', '.join(fewer)}: it does not read the encoders, so one "
                           "offset set stands for all)" if fewer else "")
    lines = [f"# Shortest cycle: {spec.path.stem}", "",
             f"time_scale from {sc.slowest:g} down to {sc.fastest:g} ({sc.coarse} coarse scales, then bisection to "
             f"{sc.tolerance:.0%}); each scale judged on {n_cases} cases (offsets x payloads), failing at the first "
             "case that fails.", "",
             ]  # fmt: skip
    if len(table):
        lines += [f"![Amplifiers against the shortest cycle]({FIGURE})", "", "## Every wiring", "",
                  wiring_table(table), "## The searches", ""]  # fmt: skip
    lines += ["| variant | wiring | amplifiers | shortest scale | cycle | fails first below it | runs |",
              "|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        scale = "none in the range" if pd.isna(r["shortest_scale"]) else f"{r['shortest_scale']:.3g}"
        if not r.get("finished", True):
            scale = "unfinished (interrupted: the same command resumes it)"
        elif pd.isna(r["failed_at"]) and not pd.isna(r["shortest_scale"]):
            scale += " (the range's fastest: every scale held)"
        cycle = "" if pd.isna(r["cycle_s"]) else f"{r['cycle_s']:.3g} s"
        fails = "" if pd.isna(r["failed_at"]) else f"{r['fails_first']} (at {r['failed_at']:.3g})"
        lines.append(f"| {r['variant'] or '-'} | {r['wiring']} | {r['amplifiers']} | {scale} | {cycle} | {fails} | "
                     f"{r['runs']} ({r['reused']} reused) |")  # fmt: skip
    return "\n".join(lines) + "\n"
