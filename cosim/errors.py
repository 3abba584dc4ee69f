"""The exceptions of the API, one hierarchy; the command line maps each to its exit code."""

from __future__ import annotations

__all__ = ["CosimError", "InputError", "RunAborted", "EXIT_OK", "EXIT_SPEC_FAILED", "EXIT_BAD_INPUT", "EXIT_ABORTED"]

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
