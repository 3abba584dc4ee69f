"""The Python API: everything the ``cosim`` command line does, as functions that return objects.

Each ``cosim`` sub-command is a thin layer over one of these functions. They raise exceptions of
one hierarchy (:class:`~cosim.errors.CosimError`; bad input is :class:`~cosim.errors.InputError`,
which carries the file, the key and the value); only the command line turns them into exit codes.

>>> import cosim
>>> run = cosim.run("scenarios/lti_switched_12bit.yaml", set={"duration": 0.5})  # doctest: +SKIP
>>> run.passed, run.metrics["abs_error_mean_m"]  # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import API_NAMES
from .errors import InputError

if TYPE_CHECKING:  # pandas loads while the loop runs (cosim.runner), not before: a run starts 0.4 s sooner
    import pandas as pd

    from .results.run import Run
    from .scenario import Scenario

__all__ = list(API_NAMES)  # the names cosim re-exports: one list, in cosim/__init__.py

Overrides = dict[str, Any] | list[str] | None


def __getattr__(name: str):
    # the two classes load with their modules when first asked: a report or a comparison needs neither, and the
    # scenario model (pydantic) was a fifth of `cosim report`'s time
    if name == "Run":
        from .results.run import Run

        return Run
    if name == "Scenario":
        from .scenario import Scenario

        return Scenario
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def load_scenario(source: str | Path | dict | Scenario, *, set: Overrides = None, overlay=None) -> Scenario:  # noqa: A002
    """Read and validate a scenario, with overrides.

    Parameters
    ----------
    source : path, dict or Scenario
        A scenario file, the same content as a mapping, or a scenario to derive from.
    set : dict or list of str, optional
        Overrides of dotted keys, ``{"controller.mpc.Ns": 5}`` or ``["controller.mpc.Ns=5"]``
        (values parsed as YAML), applied after ``overlay``.
    overlay : path or dict, optional
        A file (such as a tuning's ``best.yaml``) or mapping of dotted-key overrides.

    Returns
    -------
    Scenario
        Validated, every default filled in; :meth:`Scenario.source` says where it came from.

    Raises
    ------
    InputError
        The first problem, naming the file, the key and the value.
    """
    from .scenario_files import derive
    from .scenario_files import load_scenario as load_file

    set = _overrides_arg(set)  # noqa: A001
    overlay = overlay if isinstance(overlay, dict) else _path_arg(overlay, "overlay")
    if isinstance(source, (str, Path)):
        scn, _ = load_file(source, set, overlay)
        return scn
    from .scenario import Scenario

    if isinstance(source, Scenario):
        return derive(source.resolved(), source.source(), overlay, set)
    if isinstance(source, dict):
        return derive(source, {"file": "<dict>", "base_dir": str(Path.cwd())}, overlay, set)
    raise InputError(f"expected a scenario file, a mapping or a Scenario, got {type(source).__name__}")


def _path_arg(value, key: str) -> Path | None:
    """A path argument of the API, or :class:`InputError` naming it."""
    if value is None:
        return None
    if isinstance(value, (str, Path)) or hasattr(value, "__fspath__"):
        return Path(value)
    raise InputError(f"expected a path, got {type(value).__name__} {value!r}", key=key)


def _overrides_arg(value) -> Overrides:
    """``set=``: a mapping of dotted keys, a list of ``KEY=VALUE`` strings, or one such string."""
    if value is None:
        return None
    if isinstance(value, str):
        return [value]
    if isinstance(value, dict):
        bad = next((k for k in value if not isinstance(k, str)), None)
        if bad is not None:
            raise InputError(f"expected dotted keys (strings), got {bad!r}", key="set")
        return value
    if isinstance(value, (list, tuple)):
        bad = next((v for v in value if not isinstance(v, str)), None)
        if bad is not None:
            raise InputError(f"expected KEY=VALUE strings, got {bad!r}", key="set")
        return list(value)
    raise InputError(f"expected a mapping or a list of KEY=VALUE, got {type(value).__name__}", key="set")


def _commissioned(scn: Scenario, notify=None) -> Scenario:
    """The scenario with its controller's model identified on its plant (``controller.model.identify``, cached)
    or told the plant's parameters (``from_plant``); else itself."""
    if scn.controller.model.identify or scn.controller.model.from_plant:
        from .commissioning import commissioned

        return commissioned(scn, say=notify)
    return scn


def default_out(scn: Scenario, root: str | Path = "results", suffix: str = "") -> Path:
    """Where ``cosim run`` writes a scenario's results without ``--out``: ``results/<name>``, or
    ``results/<name>+<8 hex digits>`` when the run has overrides, so it never lands on the file's own run.
    ``suffix`` follows the name (``cosim identify``: ``.identify``)."""
    overrides = scn.source().get("overrides") or {}
    from .scenario_files import overrides_tag

    name = scn.name + suffix + (f"+{overrides_tag(overrides)}" if overrides else "")
    return Path(root) / name


def run(
    scenario: str | Path | dict | Scenario,
    *,
    set: Overrides = None,  # noqa: A002 - the CLI's word
    overlay=None,
    out: str | Path | None = None,
    junit: str | Path | None = None,
    figures: bool = False,
    overwrite: bool = False,
    progress: bool = False,
    notify=None,
) -> Run:
    """Run one scenario: validate it whole, co-simulate, evaluate the specs.

    Parameters
    ----------
    scenario : path, dict or Scenario
        What to run (see :func:`load_scenario`).
    set, overlay
        Overrides, as in :func:`load_scenario`.
    out : path, optional
        Write the results directory here (locked for the run's whole length). Nothing is written
        without it; :meth:`Run.save` writes later.
    junit : path, optional
        Also write a JUnit XML file, one test case per spec.
    figures : bool
        Draw the report's figures now (with ``out``; about 1.3 s for the main job). Otherwise
        :func:`report` (``cosim report DIR``) draws them when first asked.
    overwrite : bool
        Replace results of another run in ``out`` (refused otherwise).
    progress : bool
        A progress bar on a terminal or in a Jupyter notebook.
    notify : callable, optional
        ``notify(message)`` is told of slow one-off steps before they start (compiling kernels).

    Returns
    -------
    Run
        ``status`` ``"completed"``, ``"interrupted"`` (SIGINT or SIGTERM: what was recorded up to it) or
        ``"aborted"`` (a failure midway: what was recorded up to
        it, and ``error``); ``passed`` when every evaluated spec holds.

    Raises
    ------
    InputError
        Bad input, before anything runs (the scenario, its FMU, ``out``; a second writer of ``out``).
    """
    from .budget import check_run
    from .results.lock import ResultsLock, check_out_dir
    from .results.run import check_may_write
    from .runner import run_scenario

    wall = time.perf_counter()
    scn = load_scenario(scenario, set=set, overlay=overlay)
    check_run(scn)
    out = _path_arg(out, "out")
    junit = _path_arg(junit, "junit")
    if junit is not None:
        if Path(junit).is_dir():
            raise InputError("a directory: give the path of the JUnit file to write", file=str(junit), key="--junit")
        check_out_dir(Path(junit).parent, key="--junit")

    def go():
        return run_scenario(_commissioned(scn, notify), progress=progress, notify=notify, wall_start=wall,
                            figures=figures and out is not None)  # fmt: skip

    if out is None:
        result = go()
        if junit is not None:
            from .results.report import write_junit

            write_junit(Path(junit), result.summary)
        return result
    out = check_out_dir(out)
    with ResultsLock(out, f"cosim run {scn.source().get('file') or scn.name}"):
        identity = {"name": scn.name, "source": {"overrides": scn.source().get("overrides") or {}}}
        check_may_write(out, identity, overwrite)  # before the run: refused with nothing run
        result = go()
        result._write(out, junit, figures, overwrite=True)
    return result


def load_run(path: str | Path) -> Run:
    """A results directory read back as a :class:`Run`."""
    from .results.run import Run

    return Run.load(path)


def compare(new: str | Path | Run, baseline: str | Path | Run, *, rtol: float = 0.05, atol: float = 1e-9):
    """The regression gate (``cosim compare``): ``new`` against ``baseline``, each a results folder or a saved
    :class:`Run`.

    A figure (a spec's value, an error metric; lower is better) regresses when it exceeds
    ``baseline (1 + rtol) + atol`` in SI units; a spec that passed and now fails always does. Timing is not
    compared. Returns a :class:`~cosim.results.compare.Comparison` (``regressed``, ``rows``, ``differences``;
    ``str()`` of it is the command's table).

    >>> c = cosim.compare("results/new", "results/baseline", rtol=0.1)  # doctest: +SKIP
    >>> c.regressed, [r["figure"] for r in c.rows if r["verdict"] == "REGRESSION"]  # doctest: +SKIP
    """
    from .results.compare import compare as _compare
    from .results.run import Run

    def folder(x, key: str) -> Path:
        if isinstance(x, Run):
            if x.path is None:
                raise InputError("this run was never saved: compare saved runs (Run.save, or out=)", key=key)
            return Path(x.path)
        p = _path_arg(x, key)
        if p is None:
            raise InputError("expected a results folder", key=key)
        return p

    return _compare(folder(new, "new"), folder(baseline, "baseline"), rtol, atol)  # the tolerances checked there


@dataclass
class SweepResult:
    """A sweep's table (one row per run: swept values, metrics, verdict, status) and its folder."""

    table: pd.DataFrame
    path: Path

    @property
    def completed(self) -> bool:
        """Every run completed (none aborted or failed to start)."""
        return bool((self.table["status"] == "completed").all())

    @property
    def passed(self) -> bool:
        """Every run completed and passed every evaluated spec."""
        return self.completed and bool(self.table["passed"].fillna(False).astype(bool).all())

    def pass_rates(self) -> pd.DataFrame:
        """Per variant: runs, completed, spec pass rate and each spec's pass rate."""
        from .studies.sweep import pass_rates

        return pass_rates(self.table)

    def plot(self, value: str = "abs_error_mean_m", x: str | None = None):
        """A matplotlib figure of a column (a metric, ``spec.<name>``) over a swept key (default: the first
        numeric one), a line per variant or per value of the other swept keys; inline in a notebook."""
        from .studies.sweep_report import plot_sweep

        return plot_sweep(self.table, value, x)


def sweep(
    path: str | Path,
    *,
    out: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    figures: bool = False,
    overlay: str | Path | None = None,
    progress: bool = False,
) -> SweepResult:
    """Run or resume a sweep file (variants x grid x Monte-Carlo draws).

    The whole file is validated, every run and the pivot included, before the first run. Runs
    already completed in ``out`` (default ``results/sweeps/<file stem>``) are reused, so a
    sweep is a study on disk that every call resumes; ``out`` is locked while the sweep runs.
    ``overlay`` (a file of dotted-key overrides, such as a tuning's ``best.yaml``) changes the
    base scenario before the sweep's own ``set``.
    """
    from .studies.sweep import run_sweep

    out = _path_arg(out, "out")
    out = Path(out) if out is not None else Path("results") / "sweeps" / Path(path).stem
    table, out_dir = run_sweep(
        path, out, workers=workers, progress=progress, scheduler=scheduler, figures=figures, overlay=overlay
    )
    return SweepResult(table, out_dir)


@dataclass
class CycleResult:
    """A shortest-cycle study: ``table`` (a row per variant and wiring) and the folder ``path``."""

    table: pd.DataFrame
    path: Path


def cycle(
    path: str | Path,
    *,
    out: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = False,
) -> CycleResult:
    """Run or resume a shortest-cycle study: per variant and wiring, the shortest ``trajectory.time_scale`` from
    which every slower scale holds every spec on every case (encoder offsets drawn per encoder, payloads).

    A coarse grid from the slowest scale down, then bisection; every run in its own folder of ``out`` (default
    ``results/cycles/<file stem>``), so a second call reuses them. The whole file is checked first.
    """
    from .studies.cycle import run_cycle

    out = _path_arg(out, "out")
    out = Path(out) if out is not None else Path("results") / "cycles" / Path(path).stem
    table, out_dir = run_cycle(path, out, workers=workers, progress=progress, scheduler=scheduler)
    return CycleResult(table, out_dir)


@dataclass
class TuneResult:
    """A study's outcome: its folder, the best trial and the table of every trial."""

    path: Path
    trials: pd.DataFrame
    best_params: dict | None
    best_value: float | None
    passed: bool
    complete: int  # trials that finished with a value (failed ones are in the table too)

    @property
    def best_overlay(self) -> Path | None:
        """``best.yaml``: the overlay that runs the best trial's configuration (``cosim run BASE --overlay``)."""
        p = self.path / "best.yaml"
        return p if p.is_file() else None


def tune(
    path: str | Path,
    *,
    trials: int = 20,
    out: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    storage: str | None = None,
    progress: bool = False,
    overlay: str | Path | None = None,
) -> TuneResult:
    """Run or resume a tuning study (Optuna) until it has ``trials`` finished trials.

    The study lives in ``storage`` (default SQLite in ``out``, itself by default
    ``results/tune/<file stem>``); calling again with more trials resumes it. ``overlay`` (such as
    ``cosim identify``'s ``identified.yaml``) changes the base scenario before the tune file's ``set:``;
    a study resumes only with the overlay it was started with, and ``best.yaml`` includes it.
    """
    from .studies.tune import run_tune

    outcome = run_tune(
        path, trials=trials, workers=workers, scheduler=scheduler, out=out, storage=storage, progress=progress,
        overlay=overlay,
    )  # fmt: skip
    return TuneResult(**outcome)


def check_fmu(fmu: str | Path, *, scenario: str | Path | Scenario | None = None, smoke: bool = True) -> list:
    """Pre-flight checks of an FMU against the plant contract.

    Returns a list of :class:`~cosim.fmu.preflight.Check` (``name``, ``status``: PASS, WARN, FAIL
    or SKIP, ``detail``). ``scenario`` supplies the mapping, the step and the parameters to check;
    ``smoke`` adds a short run in a process of its own.
    """
    from .fmu.preflight import check_fmu_path, preflight
    from .scenario import Scenario

    scn = load_scenario(scenario) if scenario is not None and not isinstance(scenario, Scenario) else scenario
    check_fmu_path(fmu)
    return preflight(fmu, scn, smoke=smoke)


def validate(path: str | Path) -> tuple[str, Any]:
    """Check any file whole, as the command that takes it would, and resolve it.

    Returns ``(kind, resolved)``: ``"scenario"`` and the resolved scenario (a dict); ``"sweep"`` and
    the list of the runs' resolved scenarios; ``"tune"`` and the evaluation runs of the study.
    """
    from .scenario import file_kind, read_yaml

    data = read_yaml(path)
    kind = file_kind(data)
    if kind == "sweep":
        from .studies.sweep import expand_sweep

        runs, _ = expand_sweep(path)
        return kind, [{"labels": r.labels, "scenario": r.data} for r in runs]
    if kind == "tune":
        from .studies.tune import load_tune

        spec = load_tune(path)
        return kind, {"runs": spec.n_runs, "space": [d.key for d in spec.space], "evaluate": spec.labels}
    if kind == "cycle":
        from .studies.cycle import load_cycle

        spec = load_cycle(path)
        return kind, {"searches": dict(spec.wirings), "cases": max(len(c) for c in spec.cases.values())}
    from .budget import check_run

    scn = load_scenario(path)
    check_run(scn)
    return "scenario", scn.resolved()


def schema(kind: str = "scenario") -> dict:
    """The JSON Schema of a ``scenario``, ``sweep``, ``tune`` or ``cycle`` file."""
    from .studies.schema import json_schema

    if kind not in ("scenario", "sweep", "tune", "cycle"):
        raise InputError(f"expected scenario, sweep, tune or cycle, got {kind!r}", key="kind")
    return json_schema(kind)


def controller_from_scenario(scenario: str | Path | dict | Scenario):
    """The scenario's controller alone, on its precomputed reference, to step by hand.

    The controller follows :class:`controller.base.Controller`: ``step(j, meas)`` at sample
    ``j`` (time ``j / rate_hz``) takes a :class:`controller.base.Measurement` (``t``, the
    quantised motor angles ``y`` [rad], and for full-state scenarios ``x_true``) and returns a
    :class:`controller.base.Command` (``u`` [V], ``sigma``, ``info``); ``reset()`` starts over.
    Its ``reference`` attribute holds the reference it follows at its own rate (``t``,
    ``theta_m``, ``u_star``, ``x_star``, ...). With ``controller.model.identify``, the plant is
    identified first (cached), as for a run.

    >>> ctrl = cosim.controller_from_scenario("scenarios/mpc_ukf_switched_12bit.yaml")  # doctest: +SKIP
    >>> from controller.base import Measurement  # doctest: +SKIP
    >>> cmd = ctrl.step(0, Measurement(t=0.0, y=ctrl.reference.theta_m[0]))  # doctest: +SKIP
    """
    from .runner import controller_for
    from .scenario import Scenario

    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    return controller_for(_commissioned(scn))


def report(paths: list[str | Path] | str | Path, format: str = "md", figures: str | Path | None = None) -> str:  # noqa: A002
    """The report of one results directory (a run, a sweep or a study), or the comparison of several runs.

    Parameters
    ----------
    paths : path or list of paths
        One run's directory (its figures are rendered if missing), a sweep's or a study's
        directory, or several runs' directories to compare (every figure overlays every run).
    format : {"md", "html"}
        Markdown, or one self-contained HTML page (figures inline).
    figures : path, optional
        Also write the (overlaid) figures there as PNG files.
    """
    from .results.report import compare_runs, markdown_to_html

    dirs = [Path(p) for p in ([paths] if isinstance(paths, (str, Path)) else paths)]
    if format not in ("md", "html"):
        raise InputError(f"expected md or html, got {format!r}", key="--format")
    for d in dirs:
        if not d.is_dir():
            raise InputError("results directory not found" if not d.exists() else "a file, not a results directory",
                             file=str(d))  # fmt: skip
    if figures is not None:
        from .results.lock import check_out_dir

        if Path(figures).exists() and not Path(figures).is_dir():
            raise InputError("a file: --figures takes a directory to write the PNG files into", file=str(figures))
        check_out_dir(Path(figures).parent if not Path(figures).exists() else Path(figures), key="--figures")
    if len(dirs) == 1 and not (dirs[0] / "summary.json").is_file():
        d = dirs[0]
        study = d / "report.md" if (d / "trials.csv").is_file() else None
        cycle = d / "cycle.md" if (d / "cycle.md").is_file() and not (d / "sweep.md").is_file() else None
        if (d / "sweep.md").is_file() or study is not None or cycle is not None:
            md_file = study or cycle or d / "sweep.md"
            md = md_file.read_text()
            if cycle is not None:
                _draw_cycle_front(d)
            if format == "md":
                return md
            if study is not None and (d / "report.html").is_file():
                return (d / "report.html").read_text()
            figs = {p.stem: p.read_bytes() for p in sorted(d.glob("*.png"))}
            return markdown_to_html(md, figs, f"{'cycle study' if cycle is not None else 'sweep'} {d.name}")
        raise InputError(
            "not a results directory (no summary.json of a run, sweep.md of a sweep, cycle.md of a cycle study or "
            "trials.csv of a study)",
            file=str(d),
        )
    for d in dirs:
        if not (d / "summary.json").is_file():
            raise InputError("not a run's results directory (no summary.json)", file=str(d))
    # one run whose figures were left for later (cosim run without --figures, a sweep's run): drawn now
    return compare_runs(dirs, format, Path(figures) if figures else None, draw_missing=len(dirs) == 1)


def _draw_cycle_front(d: Path) -> None:
    """A cycle study's figure, drawn from its table if missing (a study written before it had one)."""
    from .studies.cycle_report import FIGURE, write_front

    if not (d / FIGURE).is_file() and (d / "cycle.parquet").is_file():
        import pandas as pd

        first = (d / "cycle.md").read_text().splitlines()[:1]
        title = first[0].lstrip("# ") if first and first[0].startswith("# ") else f"Shortest cycle: {d.name}"
        write_front(pd.read_parquet(d / "cycle.parquet"), d, title)


def bench(repeat: int = 3, miqp_instances: int = 30, progress=None) -> dict:
    """Per-step timings of the real-time parts (MPC backends, UKF, plant step, loop); see ``cosim bench``.

    Returns every figure as one mapping (medians, p99 and max in microseconds, and ratios).
    """
    from .bench.suite import run_bench

    if repeat < 1:
        raise InputError(f"expected a positive number of passes, got {repeat}", key="--repeat")
    if miqp_instances < 0:
        raise InputError(f"expected a number of instances >= 0, got {miqp_instances}", key="--miqp-instances")
    return run_bench(repeat=repeat, miqp_instances=miqp_instances, progress=progress or (lambda m: None))


def export_controller(
    scenario: str | Path | dict | Scenario,
    out: str | Path,
    *,
    fmi: int = 2,
    set: Overrides = None,  # noqa: A002 - the CLI's word
    overlay=None,
    overwrite: bool = False,
    quiet: bool = True,
    notify=None,
) -> Path:
    """Export a scenario's controller as a Co-Simulation FMU that other masters run.

    The FMU holds the controller's C sources and their build description, its binary for this platform
    and everything precomputed (reference, LTV and MPC data) in its resources. Its communication step is
    the plant's; inputs are the encoder counts (or, with ``use_angles``, the motor angles, quantised
    inside by the scenario's encoder), outputs the commands, the served motor and the solver status.

    Raises
    ------
    InputError
        A controller that cannot run in C (full-state estimator, a CVXPY backend, filterpy), an
        ``out`` that exists (without ``overwrite``) or is a directory, ``fmi`` other than 2.
    """
    from fmu_plant.build import BuildError

    from .budget import check_run
    from .export import GLUE, check_exportable
    from .export import export_controller as _export

    scn = load_scenario(scenario, set=set, overlay=overlay)
    check_run(scn)
    if fmi not in GLUE:
        raise InputError(f"expected 2 or 3, got {fmi!r}", key="--fmi")
    check_exportable(scn, scn.source().get("file") or "<scenario>")
    out = _path_arg(out, "out")
    if out.is_dir():
        raise InputError("a directory: give the path of the .fmu file to write", file=str(out), key="--out")
    if out.exists() and not overwrite:
        raise InputError("exists: give --overwrite to replace it", file=str(out), key="--out")
    if out.suffix != ".fmu":
        raise InputError("expected a path ending in .fmu", file=str(out), key="--out")
    from .results.lock import check_out_dir

    check_out_dir(out.parent, key="--out")
    if notify is not None:
        notify(f"precomputing and building {out} ...")
    try:
        return _export(_commissioned(scn), out, fmi=fmi, quiet=quiet)
    except BuildError as exc:
        raise InputError(str(exc), file=str(out), key="--out") from None


def identify(
    scenario: str | Path | dict | Scenario,
    *,
    set: Overrides = None,  # noqa: A002 - the CLI's word
    overlay=None,
    out: str | Path | None = None,
    data: str | Path | None = None,
    figures: bool = True,
    overwrite: bool = False,
    progress: bool = False,
    notify=None,
):
    """Identify the scenario's plant: run the ``identify:`` experiments on its FMU, fit the controller's model.

    The experiments run the switched LTI on the scenario's plant, encoders and amplifier, with the
    experiments' excitation on the command; the fit simulates that closed loop on the controller's process
    model and sees only what a drive sees (the encoders and its own commands). The breakaway experiment
    then ramps each motor's torque at standstill and brackets its stiction on the fitted model.

    Parameters
    ----------
    scenario, set, overlay
        As in :func:`run`.
    out : path, optional
        Write ``experiments.npz`` (the raw data, as soon as the experiments end), ``identified.yaml`` (an
        overlay of ``controller.model.parameters``), ``summary.json``, ``report.md``, ``report.html`` and
        ``figures/``. Nothing is written without it.
    data : path, optional
        An ``experiments.npz`` written before: fit again without running the plant.
    figures, overwrite, progress, notify
        As in :func:`run`.

    Returns
    -------
    Identification
        ``status`` ``"identified"``, ``"poorly identified"`` (``poor`` names them) or ``"aborted"``
        (``error``); ``parameters`` the estimates; ``result`` the fit (intervals, correlations, residuals);
        ``breakaway`` each motor's stiction with its bracket (``identify.breakaway``; its ``stiction_ratio`` is
        in ``parameters``).

    Raises
    ------
    InputError
        Bad input, before the plant runs (the scenario, its identify section, ``out``, ``data``).
    """
    import shutil

    from .commissioning import identify_scenario
    from .commissioning.report import write_outputs
    from .commissioning.run import read_data
    from .results.lock import ResultsLock, check_out_dir
    from .results.run import check_may_write

    scn = load_scenario(scenario, set=set, overlay=overlay)
    if data is not None:
        if not Path(data).is_file():
            raise InputError("no such file", file=str(data), key="--data")
        read_data(scn, Path(data))  # checked whole before anything is written
    if out is None:
        return identify_scenario(scn, Path(data) if data else None, None, progress, notify)
    out = check_out_dir(out)
    with ResultsLock(out, f"cosim identify {scn.source().get('file') or scn.name}"):
        identity = {"name": f"{scn.name}.identify", "source": {"overrides": scn.source().get("overrides") or {}}}
        check_may_write(out, identity, overwrite)
        raw = out / "experiments.npz"
        if data is not None and Path(data).resolve() != raw.resolve():
            shutil.copyfile(data, raw)  # the folder stays self-contained: its fit can be redone from it
        ident = identify_scenario(scn, Path(data) if data else None, None if data else raw, progress, notify)
        write_outputs(ident, out, figs=figures)
    return ident


def build_fmu(
    out: str | Path | None = None,
    fmi: int = 2,
    variant: str = "builtin",
    force: bool = False,
    quiet: bool = True,
    model: str = "scara",
) -> Path:
    """Build the built-in plant FMU (cached by source hash); copied to ``out`` if given. Returns its path.

    ``model``: ``scara`` (the two-axis arm) or ``scara4`` (the four-axis machine: lift and wrist added).
    """
    from fmu_plant.build import BuildError
    from fmu_plant.build import build_fmu as _build

    if out is not None:
        from .results.lock import check_out_dir

        if Path(out).is_dir():
            raise InputError("a directory: give the path of the .fmu file to write", file=str(out))
        check_out_dir(Path(out).parent, key="--out")
    try:
        return Path(_build(out=out, fmi=fmi, variant=variant, force=force, quiet=quiet, model=model))
    except (BuildError, ValueError) as exc:
        raise InputError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
