"""The sub-commands: each parses its arguments, calls :mod:`cosim.api` and prints.

Only here do the API's exceptions and verdicts become exit codes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .commands_cache import CODES as CACHE_CODES
from .commands_cache import register as register_cache
from .commands_identify import CODES as IDENTIFY_CODES
from .commands_identify import register as register_identify
from .errors import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_OK, EXIT_SPEC_FAILED

__all__ = ["register"]

_CODES = {
    "run": "0  every spec holds\n  1  the run completed, a spec failed\n  2  bad input (nothing was run)\n"
    "  3  the run started and was aborted (what it recorded is written, with the reason)",
    "sweep": "0  every run completed and passed\n  1  a spec failed somewhere\n  2  bad input (nothing was run)\n"
    "  3  a run aborted or failed to start",
    "tune": "0  the best trial passes every evaluated spec on every run\n  1  no trial passes\n"
    "  2  bad input (nothing was run)\n  3  no trial finished",
    "cycle": "0  every search finished (its answer may be: none in the range)\n  2  bad input (nothing was run)\n"
    "  3  interrupted (the table of what finished is written; the same command resumes)",
    "report": "0  report written\n  2  bad input (no such directory, not a results directory)",
    "compare": "0  no regression\n  1  a figure regressed beyond tolerance, or a spec that passed now fails\n"
    "  2  bad input",
    "check-fmu": "0  no check failed (warnings allowed)\n  2  a check failed, or bad input",
    "bench": "0  measured\n  2  bad input",
    "build-fmu": "0  built (or found in the cache)\n  2  bad input, or the build failed",
    "export-controller": "0  exported (the FMU validates)\n  2  bad input, a controller that cannot run in C, or "
    "the build failed",
    "identify": IDENTIFY_CODES,
    "validate": "0  the file is valid (the resolved form is printed)\n  2  bad input",
    "schema": "0  printed\n  2  bad input",
    "cache": CACHE_CODES,
}


def _epilog(name: str, examples: list[str]) -> str:
    ex = "\n".join(f"  {e}" for e in examples)
    return f"examples:\n{ex}\n\nexit codes:\n  {_CODES[name]}"


def _add(sub, name: str, help_: str, description: str, examples: list[str]) -> argparse.ArgumentParser:
    return sub.add_parser(
        name,
        help=help_,
        description=description,
        epilog=_epilog(name, examples),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def _note(command: str):
    return lambda message: print(f"cosim {command}: {message}", file=sys.stderr)


# -- run ---------------------------------------------------------------------
def _num(v) -> str:
    return "-" if v is None else f"{v:.3e}"


def _nothing_judged(summary: dict) -> bool:
    return summary["status"] == "completed" and not any(not s["skipped"] for s in summary["specs"])


def _print_verdict(summary: dict, out_dir: Path, stream=sys.stdout) -> None:
    overrides = (summary.get("source") or {}).get("overrides") or {}
    label = summary["name"] + (f" (with overrides: {', '.join(overrides)})" if overrides else "")
    print(
        f"{label}: {summary['status']}, {'PASSED' if summary['passed'] else 'FAILED'}"
        f"{' (no spec was judged: a run passes on its specs)' if _nothing_judged(summary) else ''}"
        f"  ({summary['timing']['wall_s']:.1f} s wall for {summary['timing']['sim_s']:.2f} s simulated)",
        file=stream,
    )
    for s in summary["specs"]:
        verdict = "skipped" if s["skipped"] else ("pass" if s["passed"] else "FAIL")
        unit = s.get("unit", "m")
        print(f"  {s['name']:<24} {_num(s['value']):>10} <= {s['limit']:.1e} {unit}  {verdict}", file=stream)
    m = summary["metrics"]
    print(
        f"  mean |e_abs| {_num(m.get('abs_error_mean_m'))} m, sharing violations {m['sharing_violations']}, "
        f"switches {m['switches']}, fallbacks {m['solver_fallbacks']}",
        file=stream,
    )
    tm = summary["timing"]
    steps = int(tm.get("controller_steps") or 0)
    misses = tm.get("deadline_misses", 0)
    if steps and misses > 0.001 * steps:
        print(
            f"  warning: {misses} of {steps} controller steps ({100 * misses / steps:.2g} %) overran the sample "
            f"period (p99 {tm['controller_step']['p99_us']:.0f} us): the machine did not run the controller in "
            "real time; the verdict holds for the simulated loop",
            file=stream,
        )
    if summary["error"]:
        word = "interrupted" if summary["status"] == "interrupted" else "aborted"
        print(f"  {word}: {summary['error'].removeprefix('interrupted ')}" if word == "interrupted" else
              f"  aborted: {summary['error']}", file=stream)  # fmt: skip
    print(f"  results: {out_dir}", file=stream)


def _cmd_run(args: argparse.Namespace) -> int:
    from . import api

    scn = api.load_scenario(args.scenario, set=args.set, overlay=args.overlay)
    out = Path(args.out) if args.out else api.default_out(scn)
    if args.junit and Path(args.junit).is_file():
        _note("run")(f"replacing the existing {args.junit}")
    run = api.run(scn, out=out, junit=args.junit, figures=args.figures, progress=not args.quiet,
                  overwrite=args.overwrite, notify=_note("run"))  # fmt: skip
    if run.status == "interrupted":
        code = 128 + int(run.summary.get("interrupted_by") or 2)
    elif run.status != "completed":
        code = EXIT_ABORTED
    else:
        code = EXIT_OK if run.passed else EXIT_SPEC_FAILED
    quiet = code in (EXIT_OK, EXIT_SPEC_FAILED)
    if not args.quiet or not quiet:
        _print_verdict(run.summary, out, sys.stdout if quiet else sys.stderr)
    return code


# -- studies -------------------------------------------------------------------
def _cmd_sweep(args: argparse.Namespace) -> int:
    from . import api

    result = api.sweep(
        args.sweep,
        out=args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        figures=args.figures,
        overlay=args.overlay,
        progress=not args.quiet,
    )
    table = result.table
    completed = int((table["status"] == "completed").sum())
    passed = int(table["passed"].fillna(False).astype(bool).sum())
    reused = int(table["reused"].sum())
    print(
        f"{len(table)} runs: {completed} completed ({reused} reused from an earlier sweep), {passed} passed; "
        f"table: {result.path / 'sweep.md'}"
    )
    for _, row in table[table["status"] != "completed"].iterrows():
        print(f"  run {row['run']}: {row['status']}: {row['error']}", file=sys.stderr)
    if not result.completed:
        return EXIT_ABORTED
    return EXIT_OK if result.passed else EXIT_SPEC_FAILED


def _cmd_cycle(args: argparse.Namespace) -> int:
    from . import api

    result = api.cycle(args.cycle, out=args.out, workers=args.workers, scheduler=args.scheduler,
                       progress=not args.quiet)  # fmt: skip
    t = result.table
    for _, r in t.iterrows():
        if r["shortest_scale"] != r["shortest_scale"]:  # NaN: the slowest scale failed
            scale = f"none in the range ({r['fails_first']})"
        else:
            scale = f"{r['shortest_scale']:.3g} (cycle {r['cycle_s']:.3g} s)"
            if r["failed_at"] == r["failed_at"]:
                scale += f"; {r['fails_first']} at {r['failed_at']:.3g}"
        print(f"  {r['variant'] or '-'} {r['wiring']}: {scale}")
    print(f"{len(t)} searches, {int(t['runs'].sum())} runs ({int(t['reused'].sum())} reused); "
          f"table: {result.path / 'cycle.md'}")  # fmt: skip
    return EXIT_OK


def _cmd_tune(args: argparse.Namespace) -> int:
    import time

    from . import api

    t0 = time.perf_counter()
    result = api.tune(
        args.tune,
        trials=args.trials,
        out=args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        storage=args.storage,
        progress=not args.quiet,
        overlay=args.overlay,
    )
    if not result.complete:
        code, verdict = EXIT_ABORTED, "every trial failed"
    elif result.passed:
        code, verdict = EXIT_OK, "best trial passes"
    else:
        code, verdict = EXIT_SPEC_FAILED, "no trial passes"
    best = result.best_overlay
    print(
        f"tune {Path(args.tune).stem}: {verdict} ({time.perf_counter() - t0:.1f} s); "
        f"report {result.path / 'report.md'}" + (f", best {best}" if best else "")
    )
    return code


# -- results ---------------------------------------------------------------------
def _cmd_report(args: argparse.Namespace) -> int:
    from . import api

    fmt = args.format or ("html" if args.out and str(args.out).endswith(".html") else "md")
    if args.out and Path(args.out).is_dir():
        from .errors import InputError

        raise InputError("a directory: give the path of the report file to write", file=args.out, key="--out")
    text = api.report(args.dirs, fmt, args.figures)
    if args.out and Path(args.out).is_file():
        _note("report")(f"replacing the existing {args.out}")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        from .results.atomic import write_text

        write_text(Path(args.out), text)
        print(args.out)
    else:
        sys.stdout.write(text)
    return EXIT_OK


def _cmd_compare(args: argparse.Namespace) -> int:
    from . import api

    result = api.compare(args.new, args.baseline, rtol=args.rtol, atol=args.atol)
    sys.stdout.write(str(result))
    return EXIT_SPEC_FAILED if result.regressed else EXIT_OK


def _cmd_check_fmu(args: argparse.Namespace) -> int:
    from . import api
    from .fmu.preflight import format_checks

    checks = api.check_fmu(args.fmu, scenario=args.scenario, smoke=not args.no_smoke)
    print(format_checks(checks))
    return EXIT_BAD_INPUT if any(c.status == "FAIL" for c in checks) else EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    import json

    from . import api
    from .bench.suite import format_bench

    if args.json:
        from .results.lock import check_out_dir

        check_out_dir(Path(args.json).parent, key="--json")
        if Path(args.json).is_dir():
            from .errors import InputError

            raise InputError("a directory: give the path of the JSON file to write", file=args.json, key="--json")
    progress = None if args.quiet else _note("bench")
    b = api.bench(repeat=args.repeat, miqp_instances=args.miqp_instances, progress=progress)
    print(format_bench(b))
    if args.json:
        from .results.atomic import write_text

        write_text(Path(args.json), json.dumps(b, indent=2))
    return EXIT_OK


def _cmd_build_fmu(args: argparse.Namespace) -> int:
    from . import api

    print(api.build_fmu(out=args.out, fmi=args.fmi, variant=args.variant, force=args.force, quiet=not args.verbose,
                        model=args.model))  # fmt: skip
    return EXIT_OK


def _cmd_export_controller(args: argparse.Namespace) -> int:
    from . import api

    path = api.export_controller(
        args.scenario, args.out, fmi=args.fmi, set=args.set, overlay=args.overlay, overwrite=args.overwrite,
        quiet=not args.verbose, notify=None if args.quiet else _note("export-controller"),
    )  # fmt: skip
    print(path)
    return EXIT_OK


def _cmd_validate(args: argparse.Namespace) -> int:
    import yaml

    from . import api

    kind, resolved = api.validate(args.file)
    if kind == "scenario":
        print(f"# {args.file}: a valid scenario; resolved, every default filled in:")
        sys.stdout.write(yaml.safe_dump(resolved, sort_keys=False))
    elif kind == "cycle":
        n = sum(len(w) for w in resolved["searches"].values())
        print(f"# {args.file}: a valid cycle study (cosim cycle): {n} searches (variant x wiring), "
              f"{resolved['cases']} cases a scale")  # fmt: skip
    elif kind == "sweep":
        print(f"# {args.file}: a valid sweep of {len(resolved)} runs (cosim sweep); each run's swept values:")
        for i, r in enumerate(resolved):
            print(f"{i}: {r['labels']}")
    else:
        print(
            f"# {args.file}: a valid tune file (cosim tune); {resolved['runs']} evaluation runs a trial, "
            f"searching {', '.join(resolved['space'])}"
        )
    return EXIT_OK


def _cmd_schema(args: argparse.Namespace) -> int:
    import json

    from . import api

    print(json.dumps(api.schema(args.kind), indent=2))
    return EXIT_OK


def _budget_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--budget", action="append", default=[], metavar="NAME=VALUE",
                   help="raise a limit: memory_mb, runs, workers, sequences (see Troubleshooting)")  # fmt: skip


def _parallel_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster (dask.distributed), or local:N")


def register(sub: argparse._SubParsersAction) -> None:
    """Add every sub-command to the ``cosim`` parser."""
    r = _add(
        sub,
        "run",
        "run one scenario; exit 0 if every spec holds, 1 if one fails",
        "Run a scenario file: validate it whole, co-simulate the plant FMU with the controller, evaluate the "
        "specs and write the results directory (time series, summary, report; the figures with --figures, or "
        "later by cosim report DIR, which draws what is missing). Without --out the "
        "results go to results/<name>/, or to results/<name>+<hash>/ when --set or --overlay change the "
        "scenario, so a changed run never lands on the file's own results.",
        [
            "cosim run scenarios/mpc_ukf_switched_12bit.yaml",
            "cosim run scenarios/lti_switched_12bit.yaml --set sensors.encoder_bits=16 --out results/lti16",
        ],
    )
    r.add_argument("scenario", help="scenario YAML file")
    r.add_argument("--out", metavar="DIR", help="results directory (default results/<name>[+<overrides hash>]/)")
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
    r.add_argument("--figures", action="store_true",
                   help="draw the figures now (about 1.3 s; default: cosim report DIR draws them)")  # fmt: skip
    r.add_argument(
        "--overwrite", action="store_true", help="replace another run's results in --out (refused otherwise)"
    )
    r.add_argument("--quiet", action="store_true", help="no progress bar, no summary on success")
    _budget_argument(r)
    r.set_defaults(func=_cmd_run)

    w = _add(
        sub,
        "sweep",
        "run a sweep file: variants x grid x Monte-Carlo draws, resumable",
        "Run a sweep file: every run of variants x grid points x draws, each into its own directory named by "
        "its resolved scenario's hash, then the sweep table (sweep.md, .csv, .parquet) and any pivot. The whole "
        "file is checked before the first run; a second call resumes, reusing completed runs.",
        ["cosim sweep scenarios/table2_sweep.yaml --out results/table2", "cosim report results/table2"],
    )
    w.add_argument("sweep", help="sweep YAML file")
    w.add_argument("--out", metavar="DIR", help="default results/sweeps/<file name>/")
    w.add_argument("--overlay", metavar="FILE", help="dotted-key overrides of the base scenario (e.g. best.yaml)")
    _parallel_arguments(w)
    w.add_argument(
        "--figures", action="store_true", help="render each run's figures now (default: later, by cosim report DIR)"
    )
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    _budget_argument(w)
    w.set_defaults(func=_cmd_sweep)

    c = _add(
        sub,
        "cycle",
        "the shortest cycle per wiring: time_scale searched over cases, resumable",
        "For every variant and wiring of a cycle file, search trajectory.time_scale from the slowest scale down "
        "(a coarse grid, then bisection) for the shortest from which every slower scale holds every spec on every "
        "case (encoder zero offsets drawn per encoder, payloads); a scale fails at its first failing case. Every "
        "run in its own directory: a second call resumes. Writes cycle.md, .csv, .parquet.",
        ["cosim cycle two_amplifiers_cycle.yaml --out results/cycle --workers 2",
         "cosim validate two_amplifiers_cycle.yaml"],  # fmt: skip
    )
    c.add_argument("cycle", help="cycle YAML file")
    c.add_argument("--out", metavar="DIR", help="default results/cycles/<file name>/")
    _parallel_arguments(c)
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    _budget_argument(c)
    c.set_defaults(func=_cmd_cycle)

    t = _add(
        sub,
        "tune",
        "tune controller parameters against the specs over an evaluation set (Optuna), resumable",
        "Search the tune file's space with Optuna; each trial runs the evaluation set and scores it. The "
        "study lives in a database, so re-running the same command resumes it. best.yaml holds the study's "
        "set: and the best trial's values: cosim run BASE --overlay best.yaml runs what was scored.",
        ["cosim tune scenarios/tune_ukf_12bit.yaml --trials 24"],
    )
    t.add_argument("tune", help="tune YAML file")
    t.add_argument("--trials", type=int, default=20, help="finished trials the study should have (default 20)")
    _parallel_arguments(t)
    t.add_argument("--out", metavar="DIR", help="default results/tune/<file name>/")
    t.add_argument("--storage", metavar="URL", help="Optuna storage URL (default sqlite:///<out>/study.db)")
    t.add_argument("--overlay", metavar="FILE", help="dotted-key overrides of the base scenario (e.g. identified.yaml)")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    _budget_argument(t)
    t.set_defaults(func=_cmd_tune)

    b = _add(
        sub,
        "bench",
        "per-step timings: MPC (Ns=3, full set), CVXPY reference, UKF, plant, loop",
        "Time the real-time parts on recorded instances: medians, p99 and max per step, and ratios against "
        "baselines measured in the same run. Takes a few minutes.",
        ["cosim bench --json bench.json"],
    )
    b.add_argument("--json", metavar="FILE", help="also write every figure as one JSON object")
    b.add_argument("--repeat", type=int, default=3, help="passes over the recorded instances (median taken)")
    b.add_argument("--miqp-instances", type=int, default=30, metavar="N", help="MIQP timing instances (0: skip)")
    b.add_argument("--quiet", action="store_true")
    b.set_defaults(func=_cmd_bench)

    c = _add(
        sub,
        "compare",
        "regression gate: exit 1 if NEW is worse than BASELINE beyond tolerance",
        "Compare two runs' spec values and error metrics (lower is better): a figure regresses when "
        "new > baseline (1 + rtol) + atol, and a spec that passed and now fails always does. Also lists the "
        "scenario keys in which the runs differ, with a warning when they differ beyond their overrides.",
        ["cosim compare results/new results/baseline --rtol 0.1"],
    )
    c.add_argument("new", metavar="NEW_DIR")
    c.add_argument("baseline", metavar="BASELINE_DIR")
    c.add_argument("--rtol", type=float, default=0.05, help="relative tolerance (default 0.05)")
    c.add_argument("--atol", type=float, default=1e-9, help="absolute tolerance, SI units (default 1e-9)")
    c.set_defaults(func=_cmd_compare)

    k = _add(
        sub,
        "check-fmu",
        "pre-flight checks of an FMU against the plant contract; exit 0 or 2",
        "Check an FMU archive against the plant contract: interface, binary and exports, variables with "
        "their types and units, initial state, the scenario's parameters, fmpy's validation, and a short smoke "
        "run in a process of its own. A check that cannot run says why on a SKIP line.",
        ["cosim check-fmu vendor.fmu --scenario scenarios/vendor_demo_fmi3.yaml"],
    )
    k.add_argument("fmu", metavar="FMU")
    k.add_argument("--scenario", metavar="FILE", help="check with this scenario's mapping, step and parameters")
    k.add_argument("--no-smoke", action="store_true", help="skip the short smoke run")
    k.set_defaults(func=_cmd_check_fmu)

    p = _add(
        sub,
        "report",
        "report of one results directory (run, sweep or study), or a comparison of several runs",
        "Print (or write with --out) the report of a run's, a sweep's or a study's directory, rendering a "
        "sweep run's figures if they are missing; several run directories give a comparison.",
        ["cosim report results/mpc_ukf_switched_12bit --out report.html", "cosim report results/a results/b"],
    )
    p.add_argument("dirs", nargs="+", metavar="DIR")
    p.add_argument("--format", choices=("md", "html"), help="default: md, or html when --out ends in .html")
    p.add_argument("--out", metavar="FILE", help="write here instead of stdout")
    p.add_argument("--figures", metavar="DIR", help="also write the (overlaid) figures here as PNG")
    p.set_defaults(func=_cmd_report)

    v = _add(
        sub,
        "validate",
        "check a scenario, sweep or tune file whole and print it resolved",
        "Check any file as the command that takes it would, without running anything, and print the "
        "result: a scenario with every default filled in, a sweep's runs, a tune file's evaluation set.",
        ["cosim validate scenarios/mpc_ukf_switched_12bit.yaml", "cosim validate scenarios/table2_sweep.yaml"],
    )
    v.add_argument("file", metavar="FILE")
    _budget_argument(v)
    v.set_defaults(func=_cmd_validate)

    s = _add(
        sub,
        "schema",
        "print the JSON Schema of scenario, sweep or tune files",
        "Print the JSON Schema of a file kind (for editors and for checking files in other tools).",
        ["cosim schema scenario > scenario.schema.json"],
    )
    s.add_argument("kind", nargs="?", default="scenario", choices=("scenario", "sweep", "tune", "cycle"))
    s.set_defaults(func=_cmd_schema)

    f = _add(
        sub,
        "build-fmu",
        "build a built-in plant FMU (cached by source hash)",
        "Build the built-in plant as an FMI 2.0 or 3.0 Co-Simulation FMU, its binary compiled from its sources "
        "as fmpy's CMake project would (a C compiler, $CC or cc); the build is cached by the sources' hash.",
        ["cosim build-fmu --fmi 3 --out SCARA.fmu", "cosim build-fmu --variant vendor-demo --out vendor.fmu",
         "cosim build-fmu --model scara4 --out SCARA4.fmu"],
    )  # fmt: skip
    f.add_argument("--out", metavar="PATH", help="copy the FMU here (default: print the cached path)")
    f.add_argument("--model", choices=("scara", "scara4"), default="scara",
                   help="scara: the two-axis arm (default); scara4: the four-axis machine (lift, wrist)")  # fmt: skip
    f.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    f.add_argument("--variant", default="builtin", help="builtin | vendor-demo (other names, degrees)")
    f.add_argument("--force", action="store_true", help="rebuild even if cached")
    f.add_argument("--verbose", action="store_true", help="show the compiler's commands and output")
    f.set_defaults(func=_cmd_build_fmu)

    x = _add(
        sub,
        "export-controller",
        "export a scenario's controller as an FMU other masters run",
        "Export the scenario's controller (the MPC + UKF or the switched LTI) as an FMI 2.0 or FMI 3.0 (--fmi 3) "
        "Co-Simulation FMU: its C sources with the FMI headers and build description (sources/ builds with a C "
        "compiler alone), the binary for this platform, and everything precomputed in its resources. Its "
        "communication step is the plant's, and it refuses any other step or a communication point other than its "
        "own time (Error, with the expected and the received values logged). Inputs count1, count2 (encoder "
        "counts) or, with use_angles, theta_m1, theta_m2 [rad]; outputs u1, u2 [V], pattern, status, past_end. Run "
        "it beside the plant with controller: {kind: fmu, fmu: CTRL.fmu}.",
        [
            "cosim export-controller scenarios/mpc_ukf_switched_12bit.yaml --out ctrl.fmu",
            "cosim export-controller scenarios/mpc_ukf_switched_12bit.yaml --out ctrl3.fmu --fmi 3",
            "cosim export-controller scenarios/lti_switched_12bit.yaml --out lti.fmu --set duration=5",
        ],
    )
    x.add_argument("scenario", metavar="SCENARIO.yaml")
    x.add_argument("--out", metavar="CTRL.fmu", required=True, help="the FMU to write")
    x.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (2 or 3; default 2)")
    x.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a key (repeatable)")
    x.add_argument("--overlay", metavar="FILE", help="a file of dotted-key overrides, applied before --set")
    x.add_argument("--overwrite", action="store_true", help="replace an existing FMU at --out")
    x.add_argument("--verbose", action="store_true", help="show the compiler's commands and output")
    x.add_argument("--quiet", action="store_true", help="no progress messages")
    _budget_argument(x)
    x.set_defaults(func=_cmd_export_controller)

    register_identify(sub, _add)
    register_cache(sub, _add)
