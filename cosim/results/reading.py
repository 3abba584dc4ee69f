"""Reading a results folder back: every file it holds, or one line saying which is damaged and how.

A folder comes from anywhere (a CI artefact, a colleague's disk, a run killed mid-write): each reader here turns a
missing, truncated or foreign file into :class:`cosim.InputError` naming the file, never a parser's traceback.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError

__all__ = ["read_json", "read_frame", "read_columns", "read_resolved", "upgrade", "run_folder", "MAX_SUMMARY_BYTES"]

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


def run_folder(run_dir) -> Path:
    """``run_dir`` as a path, or one :class:`InputError` if it is not a directory."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError("no such results directory" if not run_dir.exists() else "a file, not a results directory",
                         file=str(run_dir))  # fmt: skip
    return run_dir


def read_columns(path: Path) -> dict:
    """A Parquet table from ``path`` as its columns (name -> numpy array), read without pandas.

    What the report's figures need, at a fraction of pandas' import; the same values as
    :func:`read_frame` (``read_frame(path)[c].to_numpy()``), a missing or damaged file the same error.
    """
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        raise InputError(f"no {path.name} in the results directory", file=str(path.parent))
    try:
        table = pq.ParquetFile(path).read()
    except OSError as exc:
        raise InputError(f"cannot read it ({exc.strerror or exc})", file=str(path)) from None
    except Exception as exc:  # pyarrow raises its own classes for a truncated or foreign file
        raise InputError(f"damaged: not a readable Parquet table ({str(exc).splitlines()[0][:120]})",
                         file=str(path)) from None  # fmt: skip
    return {name: _array(col) for name, col in zip(table.column_names, table.columns, strict=True)}


def _array(col):
    """One Parquet column as a numpy array. A number or Boolean column without nulls is read from its buffer
    as it is: pyarrow's own ``to_numpy`` loads its pandas shim, a third of a second the report's figures wait on."""
    import numpy as np
    import pyarrow as pa

    t = col.type
    if col.null_count == 0 and (pa.types.is_integer(t) or pa.types.is_floating(t) or pa.types.is_boolean(t)):
        parts = []
        for ch in (c for c in col.chunks if len(c)):
            buf = ch.buffers()[1]
            if pa.types.is_boolean(t):  # bit-packed, least significant bit first
                bits = np.unpackbits(np.frombuffer(buf, np.uint8), bitorder="little")
                parts.append(bits[ch.offset:ch.offset + len(ch)].astype(bool))
            else:
                dtype = np.dtype(t.to_pandas_dtype())
                parts.append(np.frombuffer(buf, dtype, len(ch), ch.offset * dtype.itemsize))
        if not parts:
            return np.array([], dtype=bool if pa.types.is_boolean(t) else np.dtype(t.to_pandas_dtype()))
        return parts[0] if len(parts) == 1 else np.concatenate(parts)
    return col.to_numpy()


def upgrade(summary: dict, ts):
    """An older run's summary and time series in today's form; today's unchanged.

    A folder written before the service pattern was recorded: its ``sigma`` column becomes
    ``pattern``, its ``sharing`` the amplifiers. ``ts`` is a DataFrame or a mapping of columns
    (:func:`read_columns`), and comes back as the same kind.
    """
    import numpy as np

    run = summary.get("run")
    shared = None
    if isinstance(run, dict) and "amplifiers" not in run and "sharing" in run:
        shared = bool(run.get("sharing"))
        run["amplifiers"] = [[1, 2]] if shared else [[1], [2]]
    if "pattern" not in ts and "sigma" in ts:
        sigma = np.asarray(ts["sigma"], dtype=float)
        if shared is None:
            shared = bool(np.isfinite(sigma).any())
        pattern = 1.0 - sigma if shared else np.where(np.isfinite(np.asarray(ts["u1"], dtype=float)), 0.0, np.nan)
        ts = ts.assign(pattern=pattern) if hasattr(ts, "assign") else {**ts, "pattern": pattern}
    return summary, ts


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
