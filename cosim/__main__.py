"""``python -m cosim``: the ``cosim`` command line (its console script's entry: the same exit, as fast)."""

from .cli import entry

entry()
