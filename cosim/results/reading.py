"""Reading a results folder back: every file it holds, or one line saying which is damaged and how.

A folder comes from anywhere (a CI artefact, a colleague's disk, a run killed mid-write): each reader here turns a
missing, truncated or foreign file into :class:`cosim.InputError` naming the file, never a parser's traceback.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError

__all__ = ["read_json", "read_frame", "read_resolved", "MAX_SUMMARY_BYTES"]

MAX_SUMMARY_BYTES = 50_000_000


def read_json(path: Path, what: str = "summary") -> dict:
    """A JSON object from ``path``: missing, unreadable, truncated or not an object is one :class:`InputError`."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"no {path.name} (not a results directory, or the run never got that far)",
                         file=str(path.parent))  # fmt: skip
    try:
        if path.stat().st_size > MAX_SUMMARY_BYTES:
            raise InputError(f"{path.stat().st_size} bytes: too large for a {what}", file=str(path))
        data = json.loads(path.read_bytes().decode("utf-8"))
    except InputError:
        raise
    except OSError as exc:
        raise InputError(f"cannot read it ({exc.strerror or exc})", file=str(path)) from None
    except (UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"damaged: not a valid JSON {what} ({str(exc).splitlines()[0][:120]})",
                         file=str(path)) from None  # fmt: skip
    if not isinstance(data, dict):
        raise InputError(f"damaged: expected a JSON object, got {type(data).__name__}", file=str(path))
    return data


def read_frame(path: Path):
    """A Parquet table from ``path`` (pandas), or one :class:`InputError` if it is missing or damaged."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise InputError(f"no {path.name} in the results directory", file=str(path.parent))
    try:
        return pd.read_parquet(path)
    except OSError as exc:
        raise InputError(f"cannot read it ({exc.strerror or exc})", file=str(path)) from None
    except Exception as exc:  # pyarrow raises its own classes for a truncated or foreign file
        raise InputError(f"damaged: not a readable Parquet table ({str(exc).splitlines()[0][:120]})",
                         file=str(path)) from None  # fmt: skip


def read_resolved(run_dir: Path) -> dict:
    """The run's ``scenario.resolved.yaml`` as a mapping (``{}`` if the folder has none)."""
    from ..validation import read_yaml

    f = Path(run_dir) / "scenario.resolved.yaml"
    if not f.is_file():
        return {}
    data = read_yaml(f)
    if not isinstance(data, dict):
        raise InputError("damaged: expected a mapping of keys", file=str(f))
    return data
