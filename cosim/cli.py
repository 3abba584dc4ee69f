"""The ``cosim`` command line: the top layer, over :mod:`cosim.api` (no other module imports it)."""

from __future__ import annotations

import argparse
import sys

from .errors import EXIT_BAD_INPUT, EXIT_OK, CosimError

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    argv: list[str] = []  # what main() was given, for the hint below

    def error(self, message: str) -> None:  # argparse's own errors: exit 2, one line
        if message.startswith("unrecognized arguments"):
            message += _pair_hint(self.argv)
        self.exit(EXIT_BAD_INPUT, f"cosim: error: {message}\n")


def _pair_hint(argv: list[str]) -> str:
    """``--set duration 1.5`` leaves ``1.5`` unrecognized: say that the option takes one ``KEY=VALUE``."""
    for opt, key, value in zip(argv, argv[1:], argv[2:], strict=False):
        if opt in ("--set", "--budget") and "=" not in key and not value.startswith("-"):
            return f" ({opt} takes one KEY=VALUE: write {opt} {key}={value})"
    return ""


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


def _on_sigterm(signum, frame) -> None:
    from .errors import Interrupted

    raise Interrupted(signum)


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread and signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None):  # stop as on Ctrl-C
        signal.signal(signal.SIGTERM, _on_sigterm)
    parser = build_parser()
    _Parser.argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    import os

    from .budget import ENV

    budget_before = os.environ.get(ENV)
    try:
        if getattr(args, "budget", None):
            _raise_budget(args.budget)
        return int(args.func(args))
    except CosimError as exc:
        print(f"cosim {args.command}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt as exc:
        from .errors import signal_of

        print(f"cosim {args.command}: interrupted; what was finished is kept", file=sys.stderr)
        return 128 + signal_of(exc)
    except BrokenPipeError:  # the reader went away (``cosim validate X | head``): stop quietly, no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so the exit's flush cannot fail again
        return EXIT_OK
    finally:  # the command's budget, not the caller's: main() may run again in this process
        if budget_before is None:
            os.environ.pop(ENV, None)
        else:
            os.environ[ENV] = budget_before


def _raise_budget(items: list[str]) -> None:
    """``--budget``: checked, then passed on through the environment (a sweep's worker processes see it too)."""
    import os

    from .budget import ENV, Budget

    Budget.current(items)  # one line naming the bad item, before any work
    os.environ[ENV] = ",".join(x for x in (os.environ.get(ENV), *items) if x)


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
