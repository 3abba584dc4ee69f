"""The exceptions of the API, one hierarchy; the command line maps each to its exit code."""

from __future__ import annotations

__all__ = [
    "CosimError",
    "InputError",
    "RunAborted",
    "Interrupted",
    "signal_of",
    "interrupted_message",
    "EXIT_OK",
    "EXIT_SPEC_FAILED",
    "EXIT_BAD_INPUT",
    "EXIT_ABORTED",
]

EXIT_OK = 0
EXIT_SPEC_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_ABORTED = 3


class CosimError(Exception):
    """Base class: carries the exit code the CLI returns."""

    exit_code = EXIT_ABORTED


class InputError(CosimError):
    """Bad input (scenario, FMU, arguments): one line naming file, key, value and what was expected."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, file: str | None = None, key: str | None = None, value=None) -> None:
        where = ": ".join(x for x in (file, key) if x)
        super().__init__(f"{where}: {message}" if where else message)
        self.file = file
        self.key = key
        self.value = value
        self.message = message


class RunAborted(CosimError):
    """The run started but could not finish (FMU error, solver failure, NaN)."""

    exit_code = EXIT_ABORTED


class Interrupted(KeyboardInterrupt):
    """SIGTERM (or SIGINT) while a command works: raised in the main thread, so that what was finished is kept.

    A run or a sweep stops, writes what it had with ``status: interrupted``, and the command exits 128 + the
    signal's number (130 for SIGINT, 143 for SIGTERM).
    """

    def __init__(self, signum: int = 2) -> None:
        super().__init__(signum)
        self.signum = signum


def signal_of(exc: BaseException) -> int:
    """The signal behind a ``KeyboardInterrupt`` (SIGINT unless it is an :class:`Interrupted`)."""
    return getattr(exc, "signum", 2)


def interrupted_message(signum: int, t: float) -> str:
    import signal

    try:
        name = signal.Signals(signum).name
    except ValueError:
        name = f"signal {signum}"
    return f"interrupted by {name} at t = {t:.6g} s: the results hold what was recorded up to there"
