"""Sub-commands beyond build-fmu: run, report, sweep, compare, check-fmu, bench."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the co-simulation sub-commands to the ``cosim`` parser."""
