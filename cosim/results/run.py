"""A run's results as one object: tables, summary and verdict in memory, written only when asked."""

from __future__ import annotations

import html
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from ..errors import InputError
from .atomic import write_text, write_with
from .files import controller_frame, load_run, summarise, timeseries_frame
from .lock import LOCK_NAME, ResultsLock

if TYPE_CHECKING:  # loaded by the run's writers when needed (see cosim.api)
    import pandas as pd

__all__ = ["Run", "write_results"]

# The files a results directory is made of; another run's files are never mixed in.
_RUN_FILES = ("summary.json", "timeseries.parquet", "controller.parquet", "scenario.resolved.yaml")


class Run:
    """One co-simulation run: what was run, what it recorded and its verdict.

    Attributes
    ----------
    summary : dict
        Everything ``summary.json`` holds: status, verdict, specs, metrics, timing, provenance,
        and the overrides the run was made with (``summary["source"]``).
    timeseries : pandas.DataFrame
        One row per plant step [SI units]: ``t``, the states, the references, the quantised
        motor angles ``y1 .. yK``, the commands ``u1 .. uK`` [V], the service ``pattern`` applied
        (NaN before the first command), the load's position and the errors ``e_line``, ``e_abs``
        [m]. Two-motor runs also keep the deprecated ``sigma`` (``1 - pattern`` on one amplifier,
        NaN on two), for one release.
    controller : pandas.DataFrame
        One row per controller sample: ``t``, ``j``, ``step_time_s`` and the controller's own
        figures (cost, status, estimates, ...).
    scenario : dict
        The resolved scenario (every key with its default), as ``scenario.resolved.yaml``.
    path : pathlib.Path or None
        The results directory, once written or when loaded.
    """

    def __init__(
        self,
        summary: dict,
        timeseries: pd.DataFrame,
        controller: pd.DataFrame | None = None,
        scenario: dict | None = None,
        path: Path | None = None,
    ) -> None:
        self.summary = summary
        self.timeseries = timeseries
        if controller is None:
            import pandas as pd

            controller = pd.DataFrame()
        self.controller = controller
        self.scenario = scenario or {}
        self.path = path

    # -- construction ------------------------------------------------------
    @classmethod
    def from_recording(cls, ctx, rec, wall_start: float | None = None) -> Run:
        """The run of a prepared context ``ctx`` (:class:`cosim.runner.RunContext`) and its recording."""
        t0 = time.perf_counter()
        ts = timeseries_frame(ctx, rec)
        summary = summarise(ctx, rec, ts, 0.0)
        ctrl = controller_frame(rec)
        summary["timing"]["metrics_s"] = time.perf_counter() - t0  # the tables, the specs and the metrics
        if wall_start is not None:
            summary["timing"]["wall_s"] = time.perf_counter() - wall_start
        return cls(summary, ts, ctrl, ctx.scn.resolved())

    @classmethod
    def load(cls, path: str | Path) -> Run:
        """Read a results directory back."""
        path = Path(path)
        from .reading import read_frame, read_resolved

        summary, ts = load_run(path)
        ctrl = read_frame(path / "controller.parquet") if (path / "controller.parquet").is_file() else None
        scenario = read_resolved(path)
        return cls(summary, ts, ctrl, scenario, path)

    # -- the verdict -------------------------------------------------------
    @property
    def name(self) -> str:
        return self.summary["name"]

    @property
    def status(self) -> str:
        """``completed`` or ``aborted`` (then :attr:`error` says why)."""
        return self.summary["status"]

    @property
    def passed(self) -> bool:
        """True when the run completed and every evaluated spec holds."""
        return bool(self.summary["passed"])

    @property
    def error(self) -> str | None:
        return self.summary.get("error")

    @property
    def metrics(self) -> dict:
        """The run's figures as one flat mapping: ``abs_error_mean_m``, ``line_error_max_m``, ``switches``, ...
        [SI units]; a per-spec, per-motor figure as ``motor_moving_fraction.<spec>.m<motor>`` (as the sweep
        table's columns). ``summary["metrics"]`` keeps them nested, as ``summary.json`` does."""
        from .metrics import flat_metrics

        return flat_metrics(self.summary["metrics"])

    @property
    def timing(self) -> dict:
        return self.summary["timing"]

    @property
    def specs(self) -> pd.DataFrame:
        """One row per spec: ``name``, ``signal``, ``value``, ``limit`` [m], ``passed``, ``skipped``, ..."""
        import pandas as pd

        return pd.DataFrame(self.summary["specs"])

    @property
    def overrides(self) -> dict:
        """The dotted keys the run changed against its scenario file (``--overlay``, then ``--set``)."""
        return dict((self.summary.get("source") or {}).get("overrides") or {})

    # -- output --------------------------------------------------------------
    def save(
        self, path: str | Path, *, junit: str | Path | None = None, figures: bool = False, overwrite: bool = False
    ) -> Path:
        """Write the results directory (locked while writing); returns it.

        ``figures``: draw ``figures/*.png`` now; otherwise :func:`cosim.report` draws them when first asked.

        A directory holding another scenario's results (another name or other overrides) is
        refused unless ``overwrite``; a directory another process is writing is always refused.
        """
        path = Path(path)
        with ResultsLock(path, f"saving {self.name}"):
            self._write(path, junit, figures, overwrite)
        return path

    def _write(self, path: Path, junit, figures: bool, overwrite: bool) -> None:
        """Write into ``path``; the caller holds its lock."""
        from .report import write_figures, write_junit, write_report

        check_may_write(path, self.summary, overwrite)
        t_files = time.perf_counter()
        wall_start = t_files - self.summary["timing"]["wall_s"]
        old = path / "summary.json"
        if old.is_file():  # the folder stops being a finished run before any of its files changes
            old.unlink()
        write_with(path / "timeseries.parquet", lambda f: self.timeseries.to_parquet(f, index=False))
        write_with(path / "controller.parquet", lambda f: self.controller.to_parquet(f, index=False))
        write_text(path / "scenario.resolved.yaml", yaml.safe_dump(self.scenario, sort_keys=False))
        stale = path / "figures"
        if stale.is_dir():
            for f in stale.glob("*.png"):
                f.unlink()
        t_figures = time.perf_counter()
        figs = write_figures(path, self.summary, self.timeseries, self.controller) if figures else {}
        now = time.perf_counter()
        # wall_s: from the run's start to here, figures rendered; only the text files after it are left
        # out, so summary.json and the reports show one and the same figure
        self.summary["timing"]["wall_s"] = now - wall_start
        self.summary["timing"]["files_s"] = t_figures - t_files  # the tables and the resolved scenario
        self.summary["timing"]["figures_s"] = now - t_figures if figures else 0.0
        write_report(path, self.summary, self.timeseries, figs)
        write_text(path / "summary.json", json.dumps(self.summary, indent=2))  # last: the folder is complete
        if junit is not None:
            write_junit(Path(junit), self.summary)
        self.path = path

    def plot(self, name: str | None = None):
        """The report's figures as matplotlib figures: all of them (name -> ``Figure``), or the one named.

        In a notebook a figure shows inline; elsewhere ``fig.savefig(...)``. The names are those of
        ``figures/*.png`` (``path``, ``joints``, ``abs_error``, ``line_error``, ``commands``, ...: the ones this
        run has data for).
        """
        from .figures import RunData, draw, names_for

        runs = [RunData(self.name, self.summary, self.timeseries, self.controller)]
        names = names_for(runs)
        if name is None:
            return {n: draw(n, runs) for n in names}
        if name not in names:
            raise InputError(f"expected one of {', '.join(names)}, got {name!r}", key="name")
        return draw(name, runs)

    def report(self, format: str = "md") -> str:  # noqa: A002 - the CLI's word
        """The run's report as Markdown (``md``) or a self-contained HTML page (``html``)."""
        from .figures import RunData
        from .report import figures, html_page, markdown

        if format == "md":
            return markdown([self.summary])
        if format == "html":
            figs = figures([RunData(self.name, self.summary, self.timeseries, self.controller)])
            return html_page([self.summary], figs)
        raise InputError(f"expected md or html, got {format!r}", key="format")

    def _repr_html_(self) -> str:
        verdict = "PASSED" if self.passed else (self.status.upper() if self.status != "completed" else "FAILED")
        colour = "#2a2" if self.passed else "#c22"
        rows = "".join(
            f"<tr><td>{html.escape(s['name'])}</td><td>{_num(s['value'])}</td><td>{s['limit']:.1e}</td>"
            f"<td>{'skipped' if s['skipped'] else ('pass' if s['passed'] else 'FAIL')}</td></tr>"
            for s in self.summary["specs"]
        )
        err = f"<p>{html.escape(self.error)}</p>" if self.error else ""
        return (
            f"<div><b>{html.escape(self.name)}</b>: <b style='color:{colour}'>{verdict}</b>{err}"
            "<table><tr><th>spec</th><th>value [m]</th><th>limit [m]</th><th>verdict</th></tr>"
            f"{rows}</table></div>"
        )

    def __repr__(self) -> str:
        return f"Run({self.name!r}, status={self.status!r}, passed={self.passed}, path={self.path})"


def _num(v) -> str:
    return "-" if v is None else f"{v:.3e}"


def check_may_write(path: Path, summary: dict, overwrite: bool = False) -> None:
    """Refuse to write ``summary``'s run over the results of another scenario (name or overrides)."""
    if overwrite:
        return
    old_file = path / "summary.json"
    if not old_file.is_file():
        others = [p.name for p in path.iterdir() if p.name != LOCK_NAME] if path.is_dir() else []
        if others and not any(n in _RUN_FILES for n in others):
            raise InputError(
                f"the directory is not empty and holds no run ({', '.join(sorted(others)[:3])}, ...); "
                "choose another --out, or pass --overwrite",
                file=str(path),
            )
        return
    try:
        old = json.loads(old_file.read_text())
    except (OSError, ValueError):
        return  # a broken summary: nothing readable to protect

    def overrides(s: dict) -> dict:  # a summary written before overrides were recorded had none
        return (s.get("source") or {}).get("overrides") or {}

    same = old.get("name") == summary.get("name") and overrides(old) == overrides(summary)
    if not same and old.get("name") == summary.get("name"):
        a, b = overrides(old), overrides(summary)
        moved = [f"{k}: {a.get(k, '(not set)')} -> {b.get(k, '(not set)')}" for k in sorted(set(a) | set(b))
                 if a.get(k) != b.get(k)]  # fmt: skip
        raise InputError(
            f"holds a run of this scenario ({old.get('name')!r}) with other overrides ({'; '.join(moved[:4])}"
            f"{'; ...' if len(moved) > 4 else ''}); choose another --out (without --out each set of overrides "
            "has its own folder), or pass --overwrite to replace it",
            file=str(path),
        )
    if not same:
        raise InputError(
            f"holds the results of another run ({old.get('name')!r}{', with overrides' if overrides(old) else ''}); "
            "choose another --out, or pass --overwrite to replace them",
            file=str(path),
        )


def write_results(ctx, rec, out_dir: Path, wall_start: float, junit: Path | None = None, figures: bool = True) -> dict:
    """A prepared run's recording written to ``out_dir`` (a sweep's or a study's run); returns the summary.

    ``figures=False`` leaves ``figures/`` out; ``cosim report DIR`` renders it on demand.
    """
    run = Run.from_recording(ctx, rec, wall_start)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    run._write(out_dir, junit, figures, overwrite=True)  # the caller owns out_dir (a sweep's run directory)
    return run.summary
