"""Sweeps: a base scenario times variants times a grid times Monte-Carlo draws (docs/reference/sweep.md).

Every run is validated before any runs. One directory per run under
``--out``, named by the resolved scenario's hash, so a sweep that is
interrupted and restarted skips the runs already completed. The sweep
table (one row per run) goes to ``sweep.parquet``, ``sweep.csv`` and
``sweep.md``; an optional ``pivot:`` writes a table such as the paper's
Table 2 (CSV, Markdown and a heat map).
"""

from __future__ import annotations

import ast
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..budget import check_run, check_runs, check_workers
from ..errors import InputError
from ..progress import progress_bar
from ..results.atomic import write_text, write_with
from ..results.metrics import flat_metrics
from ..scenario import parse_scenario, read_yaml, scenario_hash
from ..scenario_files import apply_overrides, drop_other_kinds_blocks
from .worker import done_summary

__all__ = ["SweepRun", "expand_sweep", "run_sweep"]


@dataclass
class SweepRun:
    index: int
    labels: dict[str, Any]  # variant, swept keys, draw
    data: dict  # the resolved scenario
    hash: str
    base_dir: str
    extra: dict = field(default_factory=dict)


def _get(data: dict, key: str):
    node = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _where(expr: str, point: dict[str, Any], file: str) -> bool:
    """Comparisons and and/or/not over the swept keys only (no calls, no arithmetic)."""
    try:
        tree = ast.parse(expr, mode="eval")
    except SyntaxError:
        raise InputError(f"cannot parse {expr!r}", file=file, key="where") from None

    def name(node) -> str:
        if isinstance(node, ast.Name):
            return node.id
        if isinstance(node, ast.Attribute):
            return f"{name(node.value)}.{node.attr}"
        raise InputError(
            f"only swept keys, numbers and comparisons are allowed, got {ast.dump(node)}", file=file, key="where"
        )

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.BoolOp):
            vals = [ev(v) for v in node.values]
            return all(vals) if isinstance(node.op, ast.And) else any(vals)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            return not ev(node.operand)
        if isinstance(node, ast.Compare):
            left = ev(node.left)
            ops = {
                ast.Lt: lambda a, b: a < b,
                ast.LtE: lambda a, b: a <= b,
                ast.Gt: lambda a, b: a > b,
                ast.GtE: lambda a, b: a >= b,
                ast.Eq: lambda a, b: a == b,
                ast.NotEq: lambda a, b: a != b,
            }
            for op, comp in zip(node.ops, node.comparators, strict=True):
                right = ev(comp)
                if type(op) not in ops or not ops[type(op)](left, right):
                    return False
                left = right
            return True
        if isinstance(node, ast.Constant):
            return node.value
        key = name(node)
        if key not in point:
            raise InputError(
                f"{key!r} is not a swept key (swept: {', '.join(point) or 'none'})", file=file, key="where"
            )
        return point[key]

    return bool(ev(tree))


def _draw(spec: dict, key: str, base_value, rng, drawn: dict, file: str):
    if not isinstance(spec, dict) or len(spec) != 1:
        raise InputError(
            "expected one of {uniform: [a, b]}, {scale_uniform: [a, b]}, {same_as: KEY}",
            file=file,
            key=f"montecarlo.vary.{key}",
        )
    ((kind, arg),) = spec.items()
    if kind in ("uniform", "scale_uniform"):
        ok = isinstance(arg, list) and len(arg) == 2
        ok = ok and all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in arg)
        if not ok or not arg[0] <= arg[1] or not math.isfinite(arg[1] - arg[0]):
            raise InputError(
                f"expected [low, high] with finite low <= high, got {arg!r}",
                file=file,
                key=f"montecarlo.vary.{key}.{kind}",
            )
        value = float(rng.uniform(arg[0], arg[1]))
        if kind == "scale_uniform":
            if base_value is None:
                raise InputError(
                    "scale_uniform needs a base value; none is known for this key",
                    file=file,
                    key=f"montecarlo.vary.{key}",
                )
            value *= float(base_value)
        return value
    if kind == "same_as":
        if arg not in drawn:
            raise InputError(
                f"same_as {arg!r}: that key must be varied before this one", file=file, key=f"montecarlo.vary.{key}"
            )
        return drawn[arg]
    raise InputError(
        f"unknown distribution {kind!r}; expected uniform, scale_uniform or same_as",
        file=file,
        key=f"montecarlo.vary.{key}",
    )


def _default_of(key: str):
    """Base value of a plant or model parameter that the scenario does not set: the nominal value."""
    from controller.model import ScaraParams

    name = key.rsplit(".", 1)[-1]
    if key.startswith(("plant.parameters.", "controller.model.parameters.")) and name in ScaraParams.names():
        return getattr(ScaraParams(), name)
    return None


def expand_sweep(path: str | Path, overlay: dict[str, Any] | None = None) -> tuple[list[SweepRun], dict]:
    """Every run of a sweep file, validated whole (pivot included). Returns the runs and the sweep's options.

    ``overlay``: dotted overrides of the base scenario, applied before the sweep's own ``set``
    (a tuning's ``best.yaml``, as ``cosim run BASE --overlay`` applies it).
    """
    from .schema import parse_sweep_file

    path = Path(path)
    spec = read_yaml(path)
    model = parse_sweep_file(spec, str(path))
    runs = expand_spec(spec, path, overlay=overlay)
    if model.pivot is not None:
        check_pivot(model.pivot.model_dump(), runs, str(path))
    return runs, {"pivot": model.pivot.model_dump() if model.pivot else None, "workers": model.workers}


# Columns of the sweep table besides the labels and the per-spec ones (cosim.results.files.summarise).
TABLE_METRICS = (
    "abs_error_mean_m",
    "abs_error_max_m",
    "line_error_max_m",
    "sharing_violations",
    "switches",
    "solver_fallbacks",
    "u_abs_max_v",
    "u_at_bound_fraction",
    "wall_s",
    "controller_p99_us",
)


def check_pivot(pivot: dict, runs: list[SweepRun], file: str) -> None:
    """A pivot's rows and columns must be swept keys, its value a column the table will have."""
    from ..scenario import did_you_mean

    labels = list(dict.fromkeys(k for r in runs for k in r.labels))
    specs = list(dict.fromkeys(s["name"] for r in runs for s in r.data.get("specs") or []))
    values = [*TABLE_METRICS, *(f"spec.{n}" for n in specs)]
    motors = max((sum(len(a) for a in r.data["controller"]["amplifiers"]) for r in runs), default=2)
    amps = max((len(r.data["controller"]["amplifiers"]) for r in runs), default=1)
    values += [f"motor_moving_fraction.{n}.m{i}" for n in specs for i in range(1, motors + 1)]
    values += [f"amplifiers.{f}.a{i}" for f in ("switch_rate_hz", "u_peak_v", "u_rms_v") for i in range(1, amps + 1)]
    for key in ("index", "columns"):
        if pivot[key] not in labels:
            hint = did_you_mean(pivot[key], labels)
            raise InputError(
                f"{pivot[key]!r} is not a swept key (swept: {', '.join(labels) or 'none'}){hint}",
                file=file,
                key=f"pivot.{key}",
            )
    if pivot["value"] not in values and pivot["value"] not in labels:
        hint = did_you_mean(pivot["value"], values) or f" (expected one of {', '.join(values[:8])}, ...)"
        raise InputError(f"{pivot['value']!r} is not a column of the sweep table{hint}", file=file, key="pivot.value")


def expand_spec(
    spec: dict,
    path: Path,
    last: dict[str, Any] | None = None,
    file: str | None = None,
    key_prefix: str = "",
    overlay: dict[str, Any] | None = None,
) -> list[SweepRun]:
    """The runs of a sweep specification (``base``, ``set``, ``variants``, ``grid``, ``where``, ``montecarlo``).

    ``last``: dotted overrides applied to every run after everything else (a tuning trial's parameters).
    Relative ``base`` paths are relative to ``path``'s folder; errors name ``file`` (default ``path``)
    and keys under ``key_prefix``.
    """
    file = file or str(path)
    kp = key_prefix

    variants = spec.get("variants") or {"": {}}
    if not isinstance(variants, dict) or not all(isinstance(v, dict) or v is None for v in variants.values()):
        raise InputError("expected NAME: {overrides} entries", file=file, key=f"{kp}variants")
    if "base" not in spec and not all((v or {}).get("base") for v in variants.values()):
        raise InputError("required key is missing (or give every variant its own base)", file=file, key=f"{kp}base")
    if not isinstance(spec.get("set") or {}, dict):
        raise InputError("expected a mapping of KEY: value overrides", file=file, key=f"{kp}set")

    def load_base(name) -> tuple[dict, Path]:
        if not isinstance(name, str):
            raise InputError(f"expected a scenario file name, got {name!r}", file=file, key=f"{kp}base")
        p = Path(name)
        if not p.is_absolute():
            p = path.resolve().parent / p
        data = read_yaml(p)
        if not isinstance(data, dict):
            raise InputError("expected a scenario (a mapping of keys)", file=str(p))
        if overlay:
            data = apply_overrides(data, overlay, file="--overlay")
        sets = flatten_overrides(spec.get("set") or {})
        return drop_other_kinds_blocks(apply_overrides(data, sets, file=file), list(sets)), p

    grid = spec.get("grid") or {}
    if not isinstance(grid, dict) or not all(
        (isinstance(v, list) and v) or (k == AMPLIFIERS and is_partitions(v)) for k, v in grid.items()
    ):
        raise InputError("expected KEY: [values...] entries (controller.amplifiers also: partitions, or "
                         "{partitions: M})", file=file, key=f"{kp}grid")  # fmt: skip
    mc = spec.get("montecarlo")
    draws, seed, vary = 1, 0, {}
    if mc is not None:
        if not isinstance(mc, dict) or set(mc) - {"draws", "seed", "vary"}:
            raise InputError("expected {draws: N, seed: S, vary: {...}}", file=file, key=f"{kp}montecarlo")
        draws, seed, vary = mc.get("draws", 1), mc.get("seed", 0), mc.get("vary") or {}
        for name, v in (("draws", draws), ("seed", seed)):
            if not isinstance(v, int) or isinstance(v, bool) or v < (1 if name == "draws" else 0):
                raise InputError(
                    f"expected an integer >= {1 if name == 'draws' else 0}, got {v!r}",
                    file=file,
                    key=f"{kp}montecarlo.{name}",
                )
        if not isinstance(vary, dict):
            raise InputError("expected KEY: {distribution} entries", file=file, key=f"{kp}montecarlo.vary")
    loaded = []
    for vname, vover in variants.items():
        vover = dict(vover or {})
        base, base_path = load_base(vover.pop("base", None) or spec.get("base"))
        vflat = flatten_overrides(vover)
        # a variant that sets controller.kind leaves the base's blocks of the other kinds behind, as --set does
        vdata = drop_other_kinds_blocks(apply_overrides(base, vflat, file=file), list(vflat))
        loaded.append((vname, vdata, base_path, wirings_grid(grid, vdata, file, kp)))
    # the count before any expansion: a grid of a billion points is refused, not enumerated ("where" can only
    # drop points, so this bounds the runs from above)
    bound = sum(math.prod(len(v) for v in g.values()) for *_, g in loaded) * draws
    check_runs(bound, file=file, what="runs (variants x grid points x draws, before where:)")
    runs: list[SweepRun] = []
    keys = list(grid)
    for vname, vdata, base_path, vgrid in loaded:
        for values in itertools.product(*(vgrid[k] for k in keys)):
            point = dict(zip(keys, values, strict=True))
            if spec.get("where") and not _where(spec["where"], point, file):
                continue
            for d in range(draws):
                rng = np.random.default_rng([seed, d])
                drawn: dict[str, Any] = {}
                for key, dist in vary.items():
                    base_value = _get(vdata, key)
                    drawn[key] = _draw(
                        dist, key, base_value if base_value is not None else _default_of(key), rng, drawn, file
                    )
                labels = {"variant": vname} if len(variants) > 1 or vname else {}
                labels.update(point)
                if mc is not None:
                    labels["draw"] = d
                    labels.update(drawn)
                where = f"{file} (run {len(runs)}: {point | drawn})"
                runs.append(make_run(vdata, {**point, **drawn, **(last or {})}, labels, len(runs),
                                     str(base_path.parent), file, where))  # fmt: skip
    return runs


def make_run(data: dict, layer: dict, labels: dict, index: int, base_dir: str, file: str, where: str) -> SweepRun:
    """One run: ``layer``'s dotted overrides on ``data`` (a layer that sets controller.kind leaves the other
    kinds' blocks behind), validated and checked against the budget (errors name ``where``), resolved and hashed."""
    data = drop_other_kinds_blocks(apply_overrides(data, layer, file=file), list(layer))
    scn = parse_scenario(data, file=where)
    check_run(scn, file=where)
    resolved = scn.resolved()
    return SweepRun(index, labels, resolved, scenario_hash(resolved), base_dir)


AMPLIFIERS = "controller.amplifiers"


def is_partitions(v) -> bool:
    return v == "partitions" or (isinstance(v, dict) and set(v) == {"partitions"})


def wirings_grid(grid: dict, vdata: dict, file: str, kp: str) -> dict:
    """``grid`` with the wiring shorthand (``controller.amplifiers: partitions`` or ``{partitions: M}``)
    replaced by every partition of the variant's plant's motors (with ``M`` amplifiers: a count or a list)."""
    v = grid.get(AMPLIFIERS)
    if not is_partitions(v):
        return grid
    from controller.topology import TopologyError, partitions
    from fmu_plant.model import model_named

    plant = vdata.get("plant") if isinstance(vdata.get("plant"), dict) else {}
    try:
        K = model_named(plant.get("model", "scara")).motors
    except (KeyError, ValueError) as exc:
        raise InputError(f"partitions need the plant's model: {exc}", file=file, key=f"{kp}grid.{AMPLIFIERS}") from None
    counts = v["partitions"] if isinstance(v, dict) else None
    if counts is not None and not (isinstance(counts, int) or (isinstance(counts, list) and counts)):
        raise InputError(f"expected a number of amplifiers or a list of them, got {counts!r}", file=file,
                         key=f"{kp}grid.{AMPLIFIERS}.partitions")  # fmt: skip
    try:
        wirings = partitions(K, counts)
    except TopologyError as exc:
        raise InputError(str(exc), file=file, key=f"{kp}grid.{AMPLIFIERS}.partitions") from None
    return {**grid, AMPLIFIERS: [[list(a) for a in p] for p in wirings]}


def flatten_overrides(d: dict, prefix: str = "") -> dict[str, Any]:
    """Nested overrides to dotted keys, except values that are whole blocks the user meant to replace."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(flatten_overrides(v, key + "."))
        else:
            out[key] = v
    return out


def _writable(table: pd.DataFrame) -> pd.DataFrame:
    """A swept key whose values include a list or a mapping (one value per encoder, say) as JSON text in every
    row, so that a column mixing them with numbers writes to Parquet and reads the same from the CSV."""
    for c in table.columns:
        if table[c].dtype == object and table[c].map(lambda v: isinstance(v, (list, dict))).any():
            table[c] = table[c].map(lambda v: None if v is None else json.dumps(v))
    return table


def _row(run: SweepRun, summary: dict, reused: bool) -> dict:
    row = {
        "run": run.hash[:16],
        **run.labels,
        "status": summary.get("status"),
        "passed": summary.get("passed"),
        "error": summary.get("error"),
        "reused": reused,
    }
    row.update(flat_metrics(summary.get("metrics")))  # a per-spec, per-motor figure: a column each
    for s in summary.get("specs") or []:
        row[f"spec.{s['name']}"] = s["value"]
        row[f"pass.{s['name']}"] = s["passed"]
    timing = summary.get("timing") or {}
    row["wall_s"] = timing.get("wall_s")
    row["controller_p99_us"] = (timing.get("controller_step") or {}).get("p99_us")
    return row


def run_sweep(
    path: str | Path,
    out: str | Path,
    workers: int | None = None,
    progress: bool = True,
    scheduler: str | None = None,
    figures: bool = False,
    overlay: str | Path | None = None,
) -> tuple[pd.DataFrame, Path]:
    """Run (or resume) a sweep. Returns ``(table, out_dir)``; ``figures``: render each run's.

    The file is validated whole first; ``out`` is locked while the sweep runs.
    """
    from ..results.lock import ResultsLock, check_out_dir
    from ..scenario_files import load_overlay

    workers = check_workers(workers)
    runs, opts = expand_sweep(path, load_overlay(overlay) if overlay is not None else None)
    out = check_out_dir(out)
    with ResultsLock(out, f"cosim sweep {path}"):
        claim_folder(out, Path(path))
        return _run_sweep(path, runs, opts, out, workers, progress, scheduler, figures), out


# what marks a results folder as one command's: the file it holds, and what the folder is called then
_FOLDER_KINDS = {"sweep": ("sweep.json", "a sweep"), "cycle": ("cycle.json", "a cycle study"),
                 "run": ("summary.json", "a run"), "tune": ("trials.csv", "a tuning study")}  # fmt: skip


def claim_folder(out: Path, path: Path, kind: str = "sweep") -> None:
    """``out`` belongs to this study file (``kind``: sweep or cycle): a folder of another file's runs, or of
    another kind of results, is refused (their tables and runs would mix); the same file again resumes."""
    name, what = _FOLDER_KINDS[kind]
    ident = out / name
    mine = str(path.resolve())
    if ident.is_file():
        try:
            other = json.loads(ident.read_text()).get("file")
        except (OSError, ValueError):
            other = None
        if other and other != mine:
            raise InputError(f"holds the runs of another {what.split(' ', 1)[1]} ({other}); choose another --out",
                             file=str(out), key="--out")  # fmt: skip
    else:
        for k, (marker, other_what) in _FOLDER_KINDS.items():
            if k != kind and (out / marker).is_file():
                raise InputError(f"holds the results of {other_what}, not of {what}; choose another --out",
                                 file=str(out))  # fmt: skip
    write_text(ident, json.dumps({"file": mine}, indent=2))


def _run_sweep(
    path, runs: list[SweepRun], opts: dict, out: Path, workers, progress, scheduler, figures
) -> pd.DataFrame:
    rows: dict[int, dict] = {}
    todo = []
    for run in runs:
        done = done_summary(out / run.hash[:16], run.hash)
        if done is not None:
            rows[run.index] = _row(run, done, True)
        else:
            todo.append(run)
    workers = workers or opts.get("workers") or max(1, (os.cpu_count() or 1))
    bar = progress_bar(progress, len(runs), "sweep", "run", len(runs) - len(todo))
    failed, interrupted = 0, None
    try:
        for run, summary in execute_runs(todo, out, workers, scheduler, figures):
            rows[run.index] = _row(run, summary, False)
            failed += summary.get("status") != "completed" or not summary.get("passed")
            if bar is not None:
                bar.update(1)
                bar.set_postfix(failed=failed)
    except KeyboardInterrupt as exc:  # SIGINT or SIGTERM: the table of what finished, then stop
        interrupted = exc
    finally:
        if bar is not None:
            bar.close()
    table = _writable(pd.DataFrame([rows[i] for i in sorted(rows)]))
    write_with(out / "sweep.parquet", lambda f: table.to_parquet(f, index=False))
    write_with(out / "sweep.csv", lambda f: table.to_csv(f, index=False))
    note = ""
    if interrupted is not None:
        note = f"**Interrupted**: {len(rows)} of {len(runs)} runs finished; the same command resumes the rest.\n\n"
    write_text(out / "sweep.md", note + (_markdown(table, Path(path).stem) if len(table) else "No run finished.\n"))
    if interrupted is not None:
        raise interrupted
    if opts.get("pivot"):
        from .sweep_report import write_pivot

        write_pivot(table, opts["pivot"], out, str(path))
        name = opts["pivot"].get("name", "pivot")  # the pivot first on the page: it fits a terminal, the runs follow
        pivot_md = (out / f"{name}.md").read_text()
        write_text(out / "sweep.md", _markdown(table, Path(path).stem, f"## {name}\n\n{pivot_md}\n"))
    return table


def execute_runs(todo: list[SweepRun], out: Path, workers: int, scheduler: str | None, figures: bool = False,
                 executor=None):  # fmt: skip
    """Yield ``(run, summary)`` as runs finish, on local processes or a Dask cluster.

    ``executor``: a :class:`~cosim.studies.executor.RunExecutor` kept open by the caller, whose workers (or
    Dask cluster) serve batch after batch; without it the workers live for this call only."""
    from contextlib import nullcontext

    from .executor import Job, RunExecutor

    if not todo:
        return
    # an FMU that allows one instance per process gets a fresh worker process for every run
    fresh = any(_once_per_process(r) for r in todo)
    by_key = {str(r.index): r for r in todo}
    # the longest first: a long run started last keeps one worker busy alone at the end
    order = sorted(todo, key=lambda r: -expected_cost(r.data))
    jobs = [Job(str(r.index), r.data, r.base_dir, str(out / r.hash[:16]), figures) for r in order]
    shared = executor is not None and not fresh  # the caller's workers, kept open after this batch
    with nullcontext(executor) if shared else RunExecutor(workers, scheduler, fresh_process=fresh) as ex:
        for job, summary in ex.run(jobs):
            yield by_key[job.key], summary


def expected_cost(data: dict) -> float:
    """A run's expected cost, for ordering only: its simulated seconds, times the MPC's horizon and free
    steps where it has them (a sample's exact search grows with both)."""
    ctrl = data.get("controller") or {}
    mpc = (ctrl.get("mpc") or {}) if ctrl.get("kind", "mpc") == "mpc" else {}
    try:
        return float(data.get("duration") or 1.0) * (1.0 + int(mpc.get("N") or 0) * (1 + int(mpc.get("Ns") or 0)) / 16)
    except (TypeError, ValueError):
        return 0.0


def _once_per_process(run: SweepRun) -> bool:
    fmu = run.data["plant"]["fmu"]
    if fmu == "builtin" or fmu.startswith("builtin:"):
        return False
    path = Path(fmu) if Path(fmu).is_absolute() else Path(run.base_dir) / fmu
    try:
        from fmpy import read_model_description

        cs = read_model_description(str(path), validate=False).coSimulation
        return bool(cs is not None and getattr(cs, "canBeInstantiatedOnlyOncePerProcess", False))
    except Exception:
        return False  # the run itself reports the broken FMU


def pass_rates(table: pd.DataFrame) -> pd.DataFrame:
    """Per variant: runs, completed, spec pass rate, and the pass rate of each spec."""
    group = table["variant"] if "variant" in table.columns else pd.Series("all", index=table.index)
    rows = []
    for name, t in table.groupby(group, sort=False):
        row = {
            "variant": name,
            "runs": len(t),
            "completed": int((t["status"] == "completed").sum()),
            "pass_rate": float(t["passed"].fillna(False).astype(bool).mean()),
        }
        for c in t.columns:
            if c.startswith("pass."):
                # only the runs where the spec was evaluated count: a window outside a run is skipped there
                evaluated = t[c].dropna()
                rate = float(evaluated.astype(bool).mean()) if len(evaluated) else "skipped"
                row[c.replace("pass.", "pass_rate.")] = rate
        rows.append(row)
    return pd.DataFrame(rows)


def _markdown(table: pd.DataFrame, title: str = "", pivot: str = "") -> str:
    """The sweep's page: its pass rates, then one row per run with what a person compares (the swept values,
    the verdict, each spec's value, the mean error); every other column is in sweep.csv."""
    rates = pass_rates(table)
    summary = "| " + " | ".join(rates.columns) + " |\n|" + "---|" * len(rates.columns) + "\n"
    for _, r in rates.iterrows():
        summary += "| " + " | ".join(f"{v:.0%}" if isinstance(v, float) else str(v) for v in r) + " |\n"
    swept = list(table.columns[1 : list(table.columns).index("status")]) if "status" in table.columns else []
    keep = ["run", *swept, "status", "passed", *[c for c in table.columns if c.startswith("spec.")],
            "abs_error_mean_m"]  # fmt: skip
    cols = [c for c in dict.fromkeys(keep) if c in table.columns]
    heading = f"# Sweep {title}\n\n" if title else ""
    heading += (f"{len(table)} runs; the table shows {len(cols)} of its {len(table.columns)} columns (every one is "
                "in sweep.csv and sweep.parquet).\n\n")  # fmt: skip
    head = heading + pivot + summary + "\n| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n"
    body = ""
    for _, r in table.iterrows():
        cells = [f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols]
        body += "| " + " | ".join(cells) + " |\n"
    return head + body
