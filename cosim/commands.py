"""Sub-commands beyond build-fmu: run, report (sweep, compare, check-fmu, bench live in their modules)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .errors import EXIT_ABORTED, EXIT_OK, EXIT_SPEC_FAILED, InputError

__all__ = ["register", "run_file"]


def run_file(
    path: str | Path,
    overrides: list[str] | None = None,
    out: str | Path | None = None,
    junit: str | Path | None = None,
    progress: bool = False,
    overlay: str | Path | None = None,
) -> tuple[int, dict, Path]:
    """Validate, run and write one scenario. Returns ``(exit_code, summary, out_dir)``."""
    from .runner import execute, prepare
    from .scenario import load_scenario

    wall = time.perf_counter()
    scn, base = load_scenario(path, overrides, overlay)
    out_dir = Path(out) if out else Path("results") / scn.name
    ctx = prepare(scn, base, str(path))
    rec = execute(ctx, progress=progress)
    from .results.files import write_results  # pandas and pyarrow: imported while the loop ran (cosim.fmu.isolation)

    summary = write_results(ctx, rec, out_dir, wall, Path(junit) if junit else None)
    if summary["status"] != "completed":
        code = EXIT_ABORTED
    else:
        code = EXIT_OK if summary["passed"] else EXIT_SPEC_FAILED
    return code, summary, out_dir


def _num(v) -> str:
    return "-" if v is None else f"{v:.3e}"


def _print_verdict(summary: dict, out_dir: Path, stream=sys.stdout) -> None:
    print(
        f"{summary['name']}: {summary['status']}, {'PASSED' if summary['passed'] else 'FAILED'}"
        f"  ({summary['timing']['wall_s']:.1f} s wall for {summary['timing']['sim_s']:.2f} s simulated)",
        file=stream,
    )
    for s in summary["specs"]:
        verdict = "skipped" if s["skipped"] else ("pass" if s["passed"] else "FAIL")
        value = "-" if s["value"] is None else f"{s['value']:.3e}"
        print(f"  {s['name']:<24} {value:>10} <= {s['limit']:.1e}  {verdict}", file=stream)
    m = summary["metrics"]
    print(
        f"  mean |e_abs| {_num(m.get('abs_error_mean_m'))} m, sharing violations {m['sharing_violations']}, "
        f"switches {m['switches']}, fallbacks {m['solver_fallbacks']}",
        file=stream,
    )
    if summary["error"]:
        print(f"  aborted: {summary['error']}", file=stream)
    print(f"  results: {out_dir}", file=stream)


def _cmd_run(args: argparse.Namespace) -> int:
    code, summary, out_dir = run_file(
        args.scenario, args.set, args.out, args.junit, progress=not args.quiet, overlay=args.overlay
    )
    if not args.quiet or code == EXIT_ABORTED:
        _print_verdict(summary, out_dir, sys.stdout if code != EXIT_ABORTED else sys.stderr)
    return code


def _cmd_report(args: argparse.Namespace) -> int:
    from .results.report import compare_runs

    dirs = [Path(d) for d in args.dirs]
    for d in dirs:
        if not d.is_dir():
            raise InputError("results directory not found", file=str(d))
    if len(dirs) == 1:
        from .results.report import ensure_figures

        if ensure_figures(dirs[0]):  # a sweep's or a study's run: its figures were left for now
            print(f"rendered {dirs[0] / 'figures'}", file=sys.stderr)
    fmt = args.format or ("html" if args.out and str(args.out).endswith(".html") else "md")
    text = compare_runs(dirs, fmt, Path(args.figures) if args.figures else None)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
        print(args.out)
    else:
        sys.stdout.write(text)
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .studies.sweep import run_sweep

    out = Path(args.out) if args.out else Path("results") / "sweeps" / Path(args.sweep).stem
    code, table, out_dir = run_sweep(
        args.sweep, out, workers=args.workers, progress=not args.quiet, scheduler=args.scheduler, figures=args.figures
    )
    n = len(table)
    completed = int((table["status"] == "completed").sum())
    passed = int(table["passed"].fillna(False).astype(bool).sum())
    reused = int(table["reused"].sum())
    print(
        f"{n} runs: {completed} completed ({reused} reused from an earlier sweep), {passed} passed; "
        f"table: {out_dir / 'sweep.md'}"
    )
    for _, row in table[table["status"] != "completed"].iterrows():
        print(f"  run {row['run']}: {row['status']}: {row['error']}", file=sys.stderr)
    return code


def _cmd_tune(args: argparse.Namespace) -> int:
    import time

    from .studies.tune import run_tune

    t0 = time.perf_counter()
    code, out = run_tune(
        args.tune,
        trials=args.trials,
        workers=args.workers,
        scheduler=args.scheduler,
        out=args.out,
        storage=args.storage,
        progress=not args.quiet,
    )
    verdict = {EXIT_OK: "best trial passes", EXIT_SPEC_FAILED: "no trial passes", EXIT_ABORTED: "every trial failed"}
    best = out / "best.yaml"
    print(
        f"tune {Path(args.tune).stem}: {verdict.get(code, code)} ({time.perf_counter() - t0:.1f} s); "
        f"report {out / 'report.md'}" + (f", best {best}" if best.is_file() else "")
    )
    return code


def _cmd_bench(args: argparse.Namespace) -> int:
    import json

    from .bench.suite import format_bench, run_bench

    if args.repeat < 1:
        raise InputError(f"expected a positive number of passes, got {args.repeat}", key="--repeat")
    if args.miqp_instances < 0:
        raise InputError(f"expected a number of instances >= 0, got {args.miqp_instances}", key="--miqp-instances")
    b = run_bench(
        repeat=args.repeat,
        miqp_instances=args.miqp_instances,
        progress=(lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr)),
    )
    print(format_bench(b))
    if args.json:
        Path(args.json).write_text(json.dumps(b, indent=2))
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from .results.compare import compare_dirs, format_comparison

    regressed, rows = compare_dirs(Path(args.new), Path(args.baseline), args.rtol, args.atol)
    sys.stdout.write(format_comparison(rows))
    print("REGRESSION" if regressed else "no regression", f"(rtol {args.rtol:g}, atol {args.atol:g})")
    return EXIT_SPEC_FAILED if regressed else EXIT_OK


def _cmd_check_fmu(args: argparse.Namespace) -> int:
    from .fmu.preflight import format_checks, preflight
    from .scenario import load_scenario

    scn = None
    if args.scenario:
        scn, _ = load_scenario(args.scenario)
    if not Path(args.fmu).is_file():
        raise InputError("FMU file not found", file=args.fmu)
    checks = preflight(args.fmu, scn, smoke=not args.no_smoke)
    print(format_checks(checks))
    return 2 if any(c.status == "FAIL" for c in checks) else 0


def _parallel_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster (dask.distributed), or local:N")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the co-simulation sub-commands to the ``cosim`` parser."""
    r = sub.add_parser(
        "run",
        help="run one scenario; exit 0 if every spec holds, 1 if one fails",
        description="Run a scenario file. Exit 0: every spec holds; 1: a spec failed; "
        "2: bad input; 3: the run was aborted (after writing what it had).",
    )
    r.add_argument("scenario", help="scenario YAML file")
    r.add_argument("--out", metavar="DIR", help="results directory (default results/<name>/)")
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set controller.mpc.Ns=5 (repeatable)",
    )
    r.add_argument(
        "--overlay",
        metavar="FILE",
        help="a YAML file of dotted-key overrides (e.g. a tuning's best.yaml), applied before every --set",
    )
    r.add_argument("--junit", metavar="FILE", help="also write a JUnit XML file (one test case per spec)")
    r.add_argument("--quiet", action="store_true", help="no progress bar, no summary on success")
    r.set_defaults(func=_cmd_run)

    w = sub.add_parser(
        "sweep",
        help="run a sweep file: variants x grid x Monte-Carlo draws, resumable",
        description="Exit 0: every run completed and passed; 1: a spec failed somewhere; "
        "2: bad input; 3: a run aborted.",
    )
    w.add_argument("sweep", help="sweep YAML file")
    w.add_argument("--out", metavar="DIR", help="default results/sweeps/<file name>/")
    _parallel_arguments(w)
    w.add_argument(
        "--figures", action="store_true", help="render each run's figures now (default: later, by cosim report DIR)"
    )
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    w.set_defaults(func=_cmd_sweep)

    t = sub.add_parser(
        "tune",
        help="tune controller parameters against the specs over an evaluation set (Optuna), resumable",
        description="Exit 0: the best trial passes every evaluated spec on every run; 1: no trial passes; "
        "2: bad input; 3: every trial failed. Re-running the same command resumes the study.",
    )
    t.add_argument("tune", help="tune YAML file")
    t.add_argument("--trials", type=int, default=20, help="finished trials the study should have (default 20)")
    _parallel_arguments(t)
    t.add_argument("--out", metavar="DIR", help="default results/tune/<file name>/")
    t.add_argument("--storage", metavar="URL", help="Optuna storage URL (default sqlite:///<out>/study.db)")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(func=_cmd_tune)

    b = sub.add_parser("bench", help="per-step timings: MPC (Ns=3, full set), CVXPY reference, UKF, plant, loop")
    b.add_argument("--json", metavar="FILE", help="also write every figure as one JSON object")
    b.add_argument("--repeat", type=int, default=3, help="passes over the recorded instances (median taken)")
    b.add_argument(
        "--miqp-instances",
        type=int,
        default=30,
        metavar="N",
        help="MIQP timing instances (0: skip)",
    )
    b.add_argument("--quiet", action="store_true")
    b.set_defaults(func=_cmd_bench)

    c = sub.add_parser("compare", help="regression gate: exit 1 if NEW is worse than BASELINE beyond tolerance")
    c.add_argument("new", metavar="NEW_DIR")
    c.add_argument("baseline", metavar="BASELINE_DIR")
    c.add_argument("--rtol", type=float, default=0.05, help="relative tolerance (default 0.05)")
    c.add_argument("--atol", type=float, default=1e-9, help="absolute tolerance, SI units (default 1e-9)")
    c.set_defaults(func=_cmd_compare)

    k = sub.add_parser("check-fmu", help="pre-flight checks of an FMU against the plant contract; exit 0 or 2")
    k.add_argument("fmu", metavar="FMU")
    k.add_argument("--scenario", metavar="FILE", help="check with this scenario's mapping, step and parameters")
    k.add_argument("--no-smoke", action="store_true", help="skip the short smoke run")
    k.set_defaults(func=_cmd_check_fmu)

    p = sub.add_parser("report", help="report of one results directory, or a comparison of several")
    p.add_argument("dirs", nargs="+", metavar="DIR")
    p.add_argument("--format", choices=("md", "html"), help="default: md, or html when --out ends in .html")
    p.add_argument("--out", metavar="FILE", help="write here instead of stdout")
    p.add_argument("--figures", metavar="DIR", help="also write the (overlaid) figures here as PNG")
    p.set_defaults(func=_cmd_report)
