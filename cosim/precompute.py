"""The reference and the MPC's LTV/QP data, cached on disk across runs.

A run spends longer building its reference (sampled 20 times finer than the
plant step) and the MPC's per-sample prediction and QP matrices than in its
loop. Both depend only on the trajectory, the nominal model, the steps and
the MPC weights, so sweeps over anything else (Ns, estimators, plant
parameters the controller is not told about, encoder offsets) and repeated
runs reuse them. Entries live under ``$SCARA_COSIM_CACHE/precompute/``
(default ``~/.cache/scara-cosim/``, as the FMU cache), keyed by a SHA-256 of
every input *and of the source of* :mod:`controller` (a code change is a new
key); each is written to a temporary file and renamed into place, so
parallel workers never read a half-written entry. A damaged entry is
rebuilt. Once the cache holds more than ``SCARA_COSIM_PRECOMPUTE_MAX_MB``
(default 500 MB; ``cosim cache`` shows and clears it) the least recently used
entries are removed, the large ones (references, MPC data) before any small
one (identifications).
``SCARA_COSIM_PRECOMPUTE_CACHE=0`` turns the cache off.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import mmap
import os
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

__all__ = ["cached_arrays", "code_version", "cache_enabled", "reference", "reference4", "mpc_data"]


@functools.cache
def code_version() -> str:
    """SHA-256 of the controller package's sources, its C library's included (the code every cached array
    comes from: the reference's deflection filter is C)."""
    import controller

    root = Path(controller.__file__).parent
    h = hashlib.sha256()
    for p in sorted(root.glob("*.py")) + sorted((root / "csrc").glob("*.[ch]")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def cache_enabled() -> bool:
    return os.environ.get("SCARA_COSIM_PRECOMPUTE_CACHE", "1") != "0"


def _root() -> Path:
    from fmu_plant.build import cache_dir

    return cache_dir().parent / "precompute"  # beside the FMU cache


def _key(kind: str, parts: dict) -> str:
    text = json.dumps({"kind": kind, "code": code_version(), **parts}, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def cached_arrays(kind: str, parts: dict, build: Callable[[], dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """``build()``'s arrays, from the cache when an entry for ``(kind, parts, code)`` exists."""
    if not cache_enabled():
        return build()
    path = _root() / f"{kind}-{_key(kind, parts)}.npz"
    if path.is_file():
        try:
            out = _map_npz(path)
            os.utime(path)  # recently used: the last to be pruned
            return out
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile):
            pass  # damaged (e.g. a disk that filled up): rebuilt and replaced below
    arrays = build()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)  # atomic: a reader sees the old entry, the new one, or none
        _prune(path.parent)
    except OSError:
        pass  # a read-only or full cache costs the speed-up, never the run
    return arrays


def _map_npz(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an uncompressed ``.npz`` as views of the file mapped into memory: no copy and no checksum
    pass over tens of megabytes, pages read as they are touched. The mapping is private (copy on write): an array
    written in place changes this process's copy, never the entry. Raises on a damaged entry."""
    with open(path, "rb") as fh:
        mm = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_COPY)
    out = {}
    with zipfile.ZipFile(path) as zf:
        for info in zf.infolist():
            if info.compress_type != zipfile.ZIP_STORED or not info.filename.endswith(".npy"):
                raise ValueError(f"{path.name}: {info.filename} is not a stored .npy")
            head = info.header_offset
            if mm[head : head + 4] != b"PK\x03\x04":
                raise ValueError(f"{path.name}: a damaged member header")
            name_len = int.from_bytes(mm[head + 26 : head + 28], "little")
            extra_len = int.from_bytes(mm[head + 28 : head + 30], "little")
            start = head + 30 + name_len + extra_len
            f = _View(mm, start)
            version = np.lib.format.read_magic(f)
            header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
            shape, fortran, dtype = header(f)
            if dtype.hasobject:
                raise ValueError(f"{path.name}: {info.filename} holds objects")
            count = int(np.prod(shape, dtype=np.int64))
            if f.pos - start + count * dtype.itemsize != info.file_size:
                raise ValueError(f"{path.name}: {info.filename} is truncated")
            a = np.frombuffer(mm, dtype=dtype, count=count, offset=f.pos)
            out[info.filename[:-4]] = a.reshape(shape, order="F" if fortran else "C")
    return out


class _View:
    """A file-like cursor over a memory map, for numpy's header reader."""

    def __init__(self, mm: mmap.mmap, pos: int) -> None:
        self.mm, self.pos = mm, pos

    def read(self, n: int) -> bytes:
        b = self.mm[self.pos : self.pos + n]
        self.pos += len(b)
        return b


SMALL_ENTRY_BYTES = 1 << 20  # pruned only after every larger entry


def _prune(root: Path) -> None:
    import time

    from .cache import precompute_limit_mb

    limit = precompute_limit_mb() * 1e6
    for p in root.glob("*.tmp"):  # a writer killed mid-write leaves its temporary file: gone after an hour
        try:
            if time.time() - p.stat().st_mtime > 3600:
                p.unlink()
        except OSError:
            pass
    entries = []
    for p in root.glob("*.npz"):
        try:
            st = p.stat()
        except OSError:  # removed by another worker meanwhile
            continue
        entries.append((st.st_mtime, st.st_size, p))
    total = sum(e[1] for e in entries)
    # the large entries go first, least recently used first, and the small only once no large is left: a small
    # entry (an identification: a few numbers from a minute of experiments) costs little room and much time to
    # rebuild, while each identified plant brings its own MPC data of some 50 MB; by age alone a sweep over a
    # dozen identified plants pushed every identification out and re-identified each plant for each variant
    for _, _, size, p in sorted((size < SMALL_ENTRY_BYTES, mtime, size, p) for mtime, size, p in entries):
        if total <= limit:
            break
        p.unlink(missing_ok=True)
        total -= size


def reference(traj, params, dt: float, n_samples: int):
    """:func:`controller.reference.build_reference`, cached."""
    from controller.reference import ReferenceTable, build_reference

    parts = {
        "poses": [[p.t, p.theta1, p.theta2] for p in traj.poses],
        "params": dataclasses.asdict(params),
        "dt": dt,
        "n": n_samples,
    }

    def build():
        ref = build_reference(traj, params, dt, n_samples)
        return {k: v for k, v in ref.__dict__.items() if isinstance(v, np.ndarray)}

    return ReferenceTable(dt=dt, **cached_arrays("reference", parts, build))


def reference4(traj, params, dt: float, n_samples: int):
    """:func:`controller.reference4.build_reference4`, cached."""
    from controller.reference import ReferenceTable
    from controller.reference4 import build_reference4

    parts = {"traj": traj.key(), "params": dataclasses.asdict(params), "dt": dt, "n": n_samples}

    def build():
        ref = build_reference4(traj, params, dt, n_samples)
        return {k: v for k, v in ref.__dict__.items() if isinstance(v, np.ndarray)}

    return ReferenceTable(dt=dt, **cached_arrays("reference4", parts, build))


def mpc_data(ref, params, opts, n_samples: int):
    """:class:`controller.mpc_data.MpcData`, cached (the parts of ``opts`` it depends on are in the key)."""
    from controller.mpc_data import MpcData

    h = hashlib.sha256()
    for name in ("x_star", "u_star"):
        h.update(np.ascontiguousarray(getattr(ref, name)).tobytes())
    parts = {
        "ref": h.hexdigest(),
        "dt": ref.dt,
        "params": dataclasses.asdict(params),
        "N": opts.N,
        "form": opts.form,
        "Q": list(opts.Q),
        "P": list(opts.P),
        "R": list(opts.R),
        "Q_arm": list(opts.Q_arm),
        "n": n_samples,
    }
    arrays = cached_arrays("mpc", parts, lambda: MpcData(ref, params, opts, n_samples).arrays())
    return MpcData.from_arrays(params, opts, ref.dt, arrays)
