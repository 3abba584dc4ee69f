"""Progress bars where a person watches: a terminal, or a Jupyter notebook (where stderr is no terminal)."""

from __future__ import annotations

import sys

__all__ = ["progress_bar", "in_notebook"]


def in_notebook() -> bool:
    """True inside a Jupyter kernel (an IPython shell of the ZMQ kind), where a widget bar shows."""
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    try:
        shell = ipython.get_ipython()
    except Exception:
        return False
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def progress_bar(enabled: bool, total: int, desc: str, unit: str, initial: int = 0, **options):
    """A tqdm bar, or None where nobody would see one (disabled, output to a file or a pipe, a CI log).

    In a notebook it is tqdm's notebook bar (text if ipywidgets is missing), elsewhere a bar on stderr.
    """
    if not enabled:
        return None
    if in_notebook():
        from tqdm.auto import tqdm

        return tqdm(total=total, initial=initial, desc=desc, unit=unit, **options)
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit=unit, file=sys.stderr, **options)
