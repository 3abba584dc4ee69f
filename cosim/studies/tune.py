"""``cosim tune``: search controller parameters against the specs over an evaluation set, with Optuna.

A study is data in a database (Optuna's RDB storage, SQLite by default), so
it survives a killed process and every command resumes it: re-running the
same command runs only the trials missing to reach ``--trials``. The parent
process alone talks to the study (ask / tell); workers only run scenarios,
so the SQLite file has one writer. Each trial's runs go to directories keyed
by the resolved scenario's hash, so a repeated point is not recomputed.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..budget import check_runs, check_workers
from ..errors import InputError
from ..progress import progress_bar
from ..scenario import parse_scenario, read_yaml
from ..scenario_files import apply_overrides

__all__ = ["TuneSpec", "Dimension", "load_tune", "run_tune", "trial_objective"]

_EVAL_KEYS = {"variants", "grid", "where", "montecarlo"}
_DISTS = ("uniform", "log_uniform", "int", "choice")
SAMPLERS = ("tpe", "random", "cmaes")


@dataclass(frozen=True)
class Dimension:
    """One searched key: a distribution over values of a dotted scenario key."""

    key: str
    kind: str  # uniform | log_uniform | int | choice
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    encoded: bool = False  # choices held as JSON text (a wiring is a list of lists; Optuna takes plain values)

    def suggest(self, trial) -> Any:
        if self.kind == "uniform":
            return trial.suggest_float(self.key, self.low, self.high)
        if self.kind == "log_uniform":
            return trial.suggest_float(self.key, self.low, self.high, log=True)
        if self.kind == "int":
            return trial.suggest_int(self.key, int(self.low), int(self.high))
        return self.decode(trial.suggest_categorical(self.key, list(self.choices)))

    def decode(self, value: Any) -> Any:
        """A trial's stored value as the scenario takes it."""
        return json.loads(value) if self.encoded and isinstance(value, str) else value

    def probe_values(self) -> list:
        return [self.decode(c) for c in self.choices] if self.kind == "choice" else [self.low, self.high]


@dataclass
class TuneSpec:
    """A validated tune file."""

    path: Path
    name: str  # the study name: the file's stem
    sweep: dict  # base, set and the evaluation set, in sweep syntax
    space: list[Dimension]
    objective: dict  # {"kind": "worst_margin"} or {"kind": "metric", "metric": NAME, "reduce": mean|max}
    sampler: str = "tpe"
    seed: int = 0
    n_runs: int = 0
    labels: list[dict] = field(default_factory=list)  # per evaluation run, in order
    overlay: dict = field(default_factory=dict)  # dotted overrides of the base (--overlay), before its set:


def _dimension(key: str, spec: Any, file: str) -> Dimension:
    where = f"space.{key}"
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in _DISTS:
        raise InputError(
            "expected one of {uniform: [low, high]}, {log_uniform: [low, high]}, {int: [low, high]}, "
            f"{{choice: [values...]}}, got {spec!r}",
            file=file,
            key=where,
        )
    from .sweep import AMPLIFIERS, is_partitions

    ((kind, arg),) = spec.items()
    if kind == "choice" and key == AMPLIFIERS and is_partitions(arg):
        return Dimension(key, "wirings", choices=(arg,))  # the plant's partitions: resolved by load_tune
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise InputError(f"expected a non-empty list of values, got {arg!r}", file=file, key=f"{where}.choice")
        return Dimension(key, kind, choices=tuple(arg))
    ok = isinstance(arg, list) and len(arg) == 2
    ok = ok and all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in arg)
    if not ok:
        raise InputError(f"expected [low, high] with two finite numbers, got {arg!r}", file=file, key=f"{where}.{kind}")
    low, high = arg
    if kind == "int" and not all(float(a).is_integer() for a in arg):
        raise InputError(f"expected two integers, got {arg!r}", file=file, key=f"{where}.int")
    if not low < high:
        raise InputError(f"empty range: low {low!r} must be below high {high!r}", file=file, key=f"{where}.{kind}")
    if kind == "log_uniform" and low <= 0:
        raise InputError(f"log_uniform needs low > 0, got {low!r}", file=file, key=f"{where}.log_uniform")
    return Dimension(key, kind, float(low), float(high))


def _resolved(d: Dimension, data: dict, file: str) -> Dimension:
    """A ``choice: partitions`` of the wiring as the plant's partitions, each held as JSON text."""
    from .sweep import AMPLIFIERS, wirings_grid

    if d.kind != "wirings":
        return d
    grid = wirings_grid({AMPLIFIERS: d.choices[0]}, data, file, "space.")
    return Dimension(d.key, "choice", choices=tuple(json.dumps(p) for p in grid[AMPLIFIERS]), encoded=True)


def _objective(spec: Any, file: str) -> dict:
    if spec in (None, "worst_margin"):
        return {"kind": "worst_margin"}
    if isinstance(spec, dict) and set(spec) <= {"metric", "reduce"} and isinstance(spec.get("metric"), str):
        reduce = spec.get("reduce", "mean")
        if reduce not in ("mean", "max"):
            raise InputError(f"expected mean or max, got {reduce!r}", file=file, key="objective.reduce")
        return {"kind": "metric", "metric": spec["metric"], "reduce": reduce}
    raise InputError(
        f"expected worst_margin or {{metric: NAME, reduce: mean | max}}, got {spec!r}", file=file, key="objective"
    )


def load_tune(path: str | Path, overlay: dict | None = None) -> TuneSpec:
    """Read and validate a tune file whole, before anything runs. ``overlay``: dotted overrides of the base
    scenario (such as ``cosim identify``'s ``identified.yaml``), applied before the file's ``set:``."""
    from .schema import parse_tune_file
    from .sweep import expand_spec

    path = Path(path)
    file = str(path)
    data = read_yaml(path)
    parse_tune_file(data, file)  # the whole file's shape, with the key of the first problem
    evaluate = data.get("evaluate") or {}
    if not isinstance(evaluate, dict):
        raise InputError(
            "expected a mapping in sweep syntax (variants, grid, where, montecarlo)", file=file, key="evaluate"
        )
    bad = set(evaluate) - _EVAL_KEYS
    if bad:
        raise InputError(
            f"unknown key (expected {', '.join(sorted(_EVAL_KEYS))})", file=file, key=f"evaluate.{sorted(bad)[0]}"
        )
    space = data.get("space")
    if not isinstance(space, dict) or not space:
        raise InputError("expected at least one KEY: {distribution} entry", file=file, key="space")
    dims = [_dimension(str(k), v, file) for k, v in space.items()]
    sweep = {"base": data["base"], "set": data.get("set") or {}, **evaluate}
    runs = expand_spec(sweep, path, file=file, key_prefix="evaluate.", overlay=overlay or None)  # valid as a whole
    dims = [_resolved(d, runs[0].data, file) for d in dims]
    swept = set(evaluate.get("grid") or {}) | set((evaluate.get("montecarlo") or {}).get("vary") or {})
    for d in dims:
        if d.key in swept:
            raise InputError(
                "this key is both searched and part of the evaluation set", file=file, key=f"space.{d.key}"
            )
    sampler = data.get("sampler", "tpe")
    if sampler not in SAMPLERS:
        raise InputError(f"expected one of {', '.join(SAMPLERS)}, got {sampler!r}", file=file, key="sampler")
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"expected an integer >= 0, got {seed!r}", file=file, key="seed")
    spec = TuneSpec(path, path.stem, sweep, dims, _objective(data.get("objective"), file), sampler, seed)
    spec.n_runs = len(runs)
    spec.labels = [r.labels for r in runs]
    spec.overlay = dict(overlay or {})
    _check_space(spec, runs[0].data, file)
    return spec


def _check_space(spec: TuneSpec, resolved: dict, file: str) -> None:
    """Each searched key must be one ``--set`` accepts: its range's ends validate at that very key.

    A cross-key failure (``Ns > N`` at one end) is left to the trials, which then FAIL with the message.
    """
    from ..runner import nominal_params

    for d in spec.space:
        for value in d.probe_values():
            try:
                data = apply_overrides(resolved, {d.key: value}, file=file)
                scn = parse_scenario(data, file=file)
                if d.key.startswith("controller.model.parameters."):
                    nominal_params(scn, file)
            except InputError as exc:
                msg = str(exc)
                if exc.key is None or exc.key == d.key or d.key.startswith(exc.key + ".") or "unknown key" in msg:
                    detail = msg.split(": ", 2)[-1] if exc.key else msg
                    raise InputError(f"{detail} (at {value!r})", file=file, key=f"space.{d.key}") from None


def trial_objective(spec: TuneSpec, summaries: list[dict]) -> tuple[float, bool, list[dict]]:
    """``(objective, passed, per_run)`` of one trial's run summaries (all completed).

    ``worst_margin``: the largest ``value / limit`` over runs and evaluated specs (< 1: all pass;
    skipped specs are left out). ``metric``: the mean or max over runs of a summary metric, a spec value
    or (``worst_margin``) each run's own worst margin.
    """
    per_run, margins, values = [], [], []
    passed = True
    for s in summaries:
        evaluated = [x for x in s.get("specs") or [] if not x.get("skipped")]
        worst = max(evaluated, key=lambda x: x["value"] / x["limit"], default=None)
        margin = worst["value"] / worst["limit"] if worst else None
        per_run.append({"worst_spec": worst["name"] if worst else None, "worst_margin": margin})
        passed = passed and bool(s.get("passed"))
        if margin is not None:
            margins.append(margin)
        if spec.objective["kind"] == "metric":
            name = spec.objective["metric"]
            # A run's own worst margin, averaged over runs, scores a configuration whose verdicts move
            # between near-equal cases (a 12-bit loop's do) by how close it keeps them all, not by its unluckiest.
            v = margin if name == "worst_margin" else (s.get("metrics") or {}).get(name)
            if v is None:
                v = next((x["value"] for x in s.get("specs") or [] if x["name"] == name and not x["skipped"]), None)
            if v is None:
                known = sorted(s.get("metrics") or {}) + [x["name"] for x in s.get("specs") or []]
                raise ValueError(f"objective metric {name!r} is not in the run's summary (known: {', '.join(known)})")
            values.append(float(v))
    if spec.objective["kind"] == "worst_margin":
        if not margins:
            raise ValueError("no spec was evaluated in any run (every window outside the runs?)")
        return max(margins), passed, per_run
    agg = max(values) if spec.objective["reduce"] == "max" else sum(values) / len(values)
    return agg, passed, per_run


def _open_study(spec: TuneSpec, storage: str):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        rdb = optuna.storages.RDBStorage(storage)
    except Exception as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"cannot open the study storage: {first}", key=f"--storage {storage}") from None
    try:
        sid = rdb.get_study_id_from_name(spec.name)
        existing = len(rdb.get_all_trials(sid, deepcopy=False))
    except KeyError:
        existing = 0
    # A resumed study must not replay the points its first command drew: the sampler's seed moves
    # on by the trials already stored (still deterministic for a given history).
    seed = spec.seed + existing
    if spec.sampler == "random":
        sampler = optuna.samplers.RandomSampler(seed=seed)
    elif spec.sampler == "cmaes":
        sampler = optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    else:
        sampler = optuna.samplers.TPESampler(seed=seed)
    study = optuna.create_study(
        storage=rdb, study_name=spec.name, sampler=sampler, direction="minimize", load_if_exists=True
    )
    # a study is scored on one configuration: resuming it with another --overlay would mix two
    stored = study.user_attrs.get("overlay", {} if existing else None)
    overlay = json.loads(json.dumps(spec.overlay, default=str))
    if stored is not None and stored != overlay:
        raise InputError(
            f"the study {spec.name!r} was run with {'--overlay ' + str(stored) if stored else 'no --overlay'}; "
            "resume it with the same, or give another --out",
            key=f"--storage {storage}",
        )
    study.set_user_attr("overlay", overlay)
    return study, rdb


def _recover(study, rdb) -> int:
    """Trials left RUNNING by an interrupted command become FAIL; returns how many."""
    from optuna.trial import TrialState

    n = 0
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING, TrialState.WAITING)):
        rdb.set_trial_user_attr(t._trial_id, "error", "interrupted: left running by an earlier command")
        rdb.set_trial_state_values(t._trial_id, TrialState.FAIL)
        n += 1
    return n


def _finished(study) -> int:
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.FAIL, TrialState.PRUNED)))


def run_tune(
    path: str | Path,
    trials: int = 20,
    workers: int | None = None,
    scheduler: str | None = None,
    out: str | Path | None = None,
    storage: str | None = None,
    progress: bool = True,
    overlay: str | Path | None = None,
) -> dict:
    """Run or resume a study until it has ``trials`` finished trials (``overlay``: a file of dotted
    overrides of the base scenario, applied before the tune file's ``set:``).

    Returns the fields of :class:`cosim.api.TuneResult`: ``path``, ``trials`` (the table),
    ``best_params``, ``best_value``, ``passed``, ``complete``.
    """
    from ..results.lock import ResultsLock, check_out_dir

    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise InputError(f"expected a whole number >= 1, got {trials!r}", key="--trials")
    workers = check_workers(workers)
    from ..scenario_files import load_overlay

    spec = load_tune(path, load_overlay(overlay) if overlay is not None else None)
    check_runs(trials * max(1, spec.n_runs), file=str(path), what=f"runs ({trials} trials x {spec.n_runs} runs each)")
    out = check_out_dir(Path(out) if out else Path("results") / "tune" / spec.name)
    with ResultsLock(out, f"cosim tune {path}"):
        return _run_tune(spec, trials, workers, scheduler, out, storage, progress)


def _run_tune(spec: TuneSpec, trials: int, workers, scheduler, out: Path, storage, progress: bool) -> dict:
    import os

    from optuna.trial import TrialState

    from .executor import RunExecutor
    from .tune_report import trials_frame, write_outputs

    storage = storage or f"sqlite:///{(out / 'study.db').resolve()}"
    study, rdb = _open_study(spec, storage)
    recovered = _recover(study, rdb)
    workers = workers or max(1, os.cpu_count() or 1)
    batch = workers if not scheduler else max(workers, 2)
    done = _finished(study)
    bar = progress_bar(progress, trials, "tune", "trial", done)
    if recovered and progress:
        print(f"cosim tune: {recovered} trial(s) left running by an earlier command marked FAIL", file=sys.stderr)
    in_flight: dict[int, object] = {}
    try:
        with RunExecutor(workers, scheduler) as ex:
            while done < trials:
                asked = [study.ask() for _ in range(min(batch, trials - done))]
                jobs, plan = _plan(spec, asked, out)
                in_flight = {t.number: t for t in asked}
                for t, err in plan["invalid"]:
                    _tell_fail(study, t, err)
                    in_flight.pop(t.number)
                    done += 1
                    _advance(bar, study)
                waiting = {n: set(keys) for n, keys in plan["needs"].items()}
                results: dict[str, dict] = dict(plan["reused"])

                ctx = (spec, study, waiting, results, in_flight, plan["needs"], bar, out)
                done += _settle(*ctx)
                for job, summary in ex.run(jobs):
                    results[job.key] = summary
                    done += _settle(*ctx)
                write_outputs(spec, study, out)
    except KeyboardInterrupt:
        for t in in_flight.values():  # the database stays consistent: nothing is left RUNNING
            _tell_fail(study, t, "interrupted (Ctrl-C)")
        write_outputs(spec, study, out)
        raise
    finally:
        if bar is not None:
            bar.close()
    write_outputs(spec, study, out)
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    best = study.best_trial if complete else None
    return {
        "path": out,
        "trials": trials_frame(spec, study),
        "best_params": {d.key: d.decode(best.params[d.key]) for d in spec.space} if best else None,
        "best_value": best.value if best else None,
        "passed": bool(best.user_attrs.get("passed")) if best else False,
        "complete": len(complete),
    }


def _plan(spec: TuneSpec, asked: list, out: Path):
    """The runs of a batch of trials: new jobs, runs already on disk, invalid trials."""
    from .executor import Job
    from .sweep import expand_spec
    from .worker import done_summary

    jobs: dict[str, Job] = {}
    reused: dict[str, dict] = {}
    needs: dict[int, list[str]] = {}
    invalid = []
    for t in asked:
        params = {d.key: d.suggest(t) for d in spec.space}
        try:
            runs = expand_spec(spec.sweep, spec.path, last=params, file=str(spec.path), overlay=spec.overlay or None)
        except InputError as exc:  # e.g. Ns > N at this point: the trial fails, the study goes on
            invalid.append((t, f"invalid point: {exc}"))
            continue
        keys = []
        for r in runs:
            run_dir = out / "runs" / r.hash[:16]
            keys.append(r.hash)
            if r.hash in jobs or r.hash in reused:
                continue
            prior = done_summary(run_dir, r.hash)
            if prior is not None:
                reused[r.hash] = prior
            else:
                jobs[r.hash] = Job(r.hash, r.data, r.base_dir, str(run_dir))
        t.set_user_attr("runs", [k[:16] for k in keys])
        needs[t.number] = keys
    return list(jobs.values()), {"reused": reused, "needs": needs, "invalid": invalid}


def _settle(spec, study, waiting: dict, results: dict, in_flight: dict, needs: dict, bar, out: Path) -> int:
    """Tell the study every trial whose runs are all in, rewriting the outputs; returns how many."""
    from .tune_report import write_outputs

    ready = [n for n, keys in waiting.items() if keys <= results.keys()]
    for n in ready:
        _tell(spec, study, in_flight.pop(n), [results[k] for k in needs[n]])
        waiting.pop(n)
        _advance(bar, study)
        write_outputs(spec, study, out)
    return len(ready)


def _tell(spec: TuneSpec, study, trial, summaries: list[dict]) -> None:
    aborted = [s for s in summaries if s.get("status") != "completed"]
    if aborted:
        _tell_fail(study, trial, f"{len(aborted)} of {len(summaries)} runs aborted; first: {aborted[0].get('error')}")
        return
    try:
        value, passed, per_run = trial_objective(spec, summaries)
    except ValueError as exc:
        _tell_fail(study, trial, str(exc))
        return
    trial.set_user_attr("passed", passed)
    trial.set_user_attr("per_run", per_run)
    study.tell(trial, value)


def _tell_fail(study, trial, error: str) -> None:
    from optuna.trial import TrialState

    trial.set_user_attr("error", error)
    trial.set_user_attr("passed", False)
    study.tell(trial, state=TrialState.FAIL)


def _advance(bar, study) -> None:
    if bar is None:
        return
    from optuna.trial import TrialState

    failed = len(study.get_trials(deepcopy=False, states=(TrialState.FAIL,)))
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    best = min((t.value for t in complete), default=None)
    bar.update(1)
    bar.set_postfix(failed=failed, best="-" if best is None else f"{best:.4g}")
