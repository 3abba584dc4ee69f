"""The ``cosim`` command line."""

from __future__ import annotations

import argparse
import sys

from .errors import EXIT_BAD_INPUT, CosimError

__all__ = ["main"]


def versions() -> dict[str, str]:
    """Versions of this package and of the libraries that shape its numbers."""
    import importlib.metadata as md
    import platform

    out = {"python": platform.python_version()}
    for dist in ("scara-cosim", "fmpy", "numpy", "scipy", "cvxpy", "osqp", "filterpy", "pandas"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def _version_line() -> str:
    return ", ".join(f"{k} {v}" for k, v in versions().items())


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own errors: exit 2, one line
        self.exit(EXIT_BAD_INPUT, f"cosim: error: {message}\n")


def _cmd_build_fmu(args: argparse.Namespace) -> int:
    from fmu_plant.build import BuildError, build_fmu

    try:
        path = build_fmu(out=args.out, fmi=args.fmi, variant=args.variant, force=args.force, quiet=not args.verbose)
    except (BuildError, ValueError) as exc:
        print(f"cosim build-fmu: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="cosim",
        description="FMI co-simulation of offset-free MPC for a SCARA robot with one shared amplifier.",
        epilog=f"versions: {_version_line()}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=_version_line())
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    b = sub.add_parser("build-fmu", help="build the built-in SCARA plant FMU (cached by source hash)")
    b.add_argument("--out", metavar="PATH", help="copy the FMU here (default: print the cached path)")
    b.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    b.add_argument("--variant", default="builtin", help="builtin | vendor-demo (other names, degrees)")
    b.add_argument("--force", action="store_true", help="rebuild even if cached")
    b.add_argument("--verbose", action="store_true", help="show cmake's output")
    b.set_defaults(func=_cmd_build_fmu)

    from . import commands

    commands.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except CosimError as exc:
        print(f"cosim {args.command}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"cosim {args.command}: interrupted", file=sys.stderr)
        return 130


def entry() -> None:  # pragma: no cover - the console script
    """``cosim``: :func:`main`, then exit without tearing the interpreter down.

    A run leaves pandas, pyarrow, matplotlib and numba's compiler loaded; freeing them module by
    module took 0.5 s after the work was done. Every result file is closed by then; the exit
    handlers (``atexit``, ``weakref.finalize``: temporary files, pools) still run.
    """
    import atexit
    import os

    code = main()
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
