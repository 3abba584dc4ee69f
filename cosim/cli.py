"""The ``cosim`` command line: the top layer, over :mod:`cosim.api` (no other module imports it)."""

from __future__ import annotations

import argparse
import sys

from .errors import EXIT_BAD_INPUT, EXIT_OK, CosimError

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own errors: exit 2, one line
        self.exit(EXIT_BAD_INPUT, f"cosim: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from .versions import version_line

    p = _Parser(
        prog="cosim",
        description="FMI co-simulation of offset-free MPC for a SCARA robot with one shared amplifier.",
        epilog="exit codes: 0 passed, 1 a spec failed, 2 bad input (nothing run), 3 aborted midway "
        f"(what was recorded is written)\nversions: {version_line()}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=version_line())
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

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
    except BrokenPipeError:  # the reader went away (``cosim validate X | head``): stop quietly, no traceback
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so the exit's flush cannot fail again
        return EXIT_OK


def entry() -> None:  # pragma: no cover - the console script
    """``cosim``: :func:`main`, then exit without tearing the interpreter down.

    A run leaves pandas, pyarrow and matplotlib loaded; freeing them module by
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
