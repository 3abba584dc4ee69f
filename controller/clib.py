"""The controller's C library (``controller/csrc``): built on first use with the system C compiler, cached by
a hash of its sources and flags, loaded with ctypes.

The same flags build it wherever it runs (no ``-ffast-math``, ``-ffp-contract=off``), so its arithmetic is
the C of the sources, operation for operation.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import tempfile
import threading
from pathlib import Path

__all__ = ["library", "is_built", "build_in_background", "sources", "source_hash", "ClibError", "FLAGS"]

HERE = Path(__file__).resolve().parent / "csrc"
# the plant's dynamics, written once with the model (fmu_plant/model): the UKF's process model, the reference's
# inverse dynamics and the LTV Jacobians are built from them
DYNAMICS = Path(__file__).resolve().parents[1] / "fmu_plant" / "model"
DYNAMICS_FILES = ("scara_dyn.c", "scara_dyn.h", "scara4_dyn.c", "scara4_dyn.h")
FLAGS = ("-O3", "-std=c99", "-fPIC", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off")  # every object file
# a drive's whole sample (ctrl_open, ctrl_step): only the exported controller FMU runs it, Python calls the parts
# (a fifth of the library's compile time, on the path of a first run)
FMU_ONLY = ("ctrl.c",)
_LOCK = threading.Lock()


class ClibError(RuntimeError):
    """The controller's C library could not be built or loaded."""


def _cache_root() -> Path:
    root = os.environ.get("SCARA_COSIM_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "scara-cosim")
    return Path(root) / "clib"


def _compiler() -> str:
    from fmu_plant.compile import compiler

    cc = compiler()
    if not cc:
        raise ClibError("no C compiler (install gcc, or set CC): the controller's C library is built at first use")
    return cc


def sources() -> list[Path]:
    """Every C source and header of the library: ``csrc/`` and the model's dynamics."""
    return sorted(HERE.glob("*.[ch]")) + [DYNAMICS / name for name in DYNAMICS_FILES]


def source_hash() -> str:
    """A hash of the library's sources (what a precompute cache keys on)."""
    h = hashlib.sha256()
    for p in sources():
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _target(cc: str) -> Path:
    h = hashlib.sha256(" ".join((cc, *FLAGS, *FMU_ONLY, source_hash())).encode())
    return _cache_root() / f"libscara_ctrl-{h.hexdigest()[:16]}.so"


def is_built() -> bool:
    """Whether this version of the sources is built and cached (else the first :func:`library` builds it)."""
    try:
        return _target(_compiler()).is_file()
    except ClibError:
        return False


@functools.lru_cache(maxsize=1)
def library() -> ctypes.CDLL:
    """The loaded library, built first if this version of its sources is not in the cache (thread-safe: a
    build started in the background is waited for)."""
    with _LOCK:
        cc = _compiler()
        target = _target(cc)
        if not target.is_file():
            _build(cc, target)
        lib = ctypes.CDLL(str(target))
        _declare(lib)
        return lib


def _build(cc: str, target: Path) -> None:
    """One compiler process per source file, in parallel, then the link; renamed into place at the end."""
    from fmu_plant.compile import run_parallel

    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=".build-") as tmp:
        srcs = [p for p in sources() if p.suffix == ".c" and p.name not in FMU_ONLY]
        objs = [Path(tmp) / (p.stem + ".o") for p in srcs]
        so = Path(tmp) / target.name
        compiles = [[cc, *FLAGS, f"-I{DYNAMICS}", "-c", "-o", str(o), str(p)] for p, o in zip(srcs, objs, strict=True)]
        link = [cc, "-shared", "-o", str(so), *map(str, objs), "-lm"]
        for what, commands in (("building", compiles), ("linking", [link])):
            failed = [out for _cmd, code, out in run_parallel(commands) if code != 0]
            if failed:
                first = (failed[0].strip().splitlines() or ["(no output)"])[0]
                raise ClibError(f"{what} the controller's C library failed: {first}")
        os.replace(so, target)  # atomic: a concurrent first use finds a whole library or none


def build_in_background() -> threading.Thread | None:
    """Start building the library in a thread (the compiler runs in child processes) if it is not cached;
    :func:`library` waits for it. Returns the thread, or ``None`` when there is nothing to build."""
    if is_built():
        return None

    def build():
        try:
            library()
        except ClibError:
            pass  # the caller's own library() call raises it again, where it can be reported

    t = threading.Thread(target=build, name="clib-build", daemon=True)
    t.start()
    return t


def _declare(lib: ctypes.CDLL) -> None:
    d, i, p = ctypes.c_double, ctypes.c_int, ctypes.c_void_p
    dp = ctypes.POINTER(ctypes.c_double)
    lib.lti_size.argtypes, lib.lti_size.restype = [i, i], ctypes.c_size_t
    lib.lti_init.argtypes, lib.lti_init.restype = [p, i, i, dp, dp, d, d, p], i
    lib.lti_reset.argtypes, lib.lti_reset.restype = [p], None
    lib.lti_step.argtypes = [p, dp, dp, dp, dp, ctypes.POINTER(i)]
    lib.lti_step.restype = None
    lib.lti_serves.argtypes, lib.lti_serves.restype = [p, i, i], i
    lg = ctypes.c_long
    lib.topo_check.argtypes, lib.topo_check.restype = [p], i
    lib.topo_serves.argtypes, lib.topo_serves.restype = [p, i, i], i
    lib.topo_set_rows.argtypes, lib.topo_set_rows.restype = [p, i, i, lg], lg
    lib.topo_switching_set.argtypes, lib.topo_switching_set.restype = [p, i, i, i, lg, p], lg
    sz = ctypes.c_size_t
    lib.qp_size.argtypes, lib.qp_size.restype = [i, i, i, i, i], sz
    lib.qp_init.argtypes, lib.qp_init.restype = [p, i, i, i, p, i, i], i
    lib.qp_solve_sequences.argtypes = [p, p, p, d, p, p, p, p, i, p, p]
    lib.qp_solve_sequences.restype = None
    lib.qp_solve_full.argtypes = [p, p, p, d, p, p, p, ctypes.c_long, p, p]
    lib.qp_solve_full.restype = None
    lib.qp_solve_set.argtypes = [p, p, p, d, p, p, p, p, i, ctypes.c_long, p, p]
    lib.qp_solve_set.restype = None
    lib.qp_reduce.argtypes, lib.qp_reduce.restype = [p, p, p, d, p, p, p, p, p, p], d
    lib.ukf_size.argtypes, lib.ukf_size.restype = [i], sz
    lib.ukf_init.argtypes, lib.ukf_init.restype = [p, i, p, p, d, p], i
    lib.ukf_predict.argtypes, lib.ukf_predict.restype = [p, p, p, p, p, p, p, p, d, i], i
    lib.ukf_prime.argtypes, lib.ukf_prime.restype = [p, p, p], i
    lib.ukf_update.argtypes, lib.ukf_update.restype = [p, p, p, p], i
    lib.ukf_interval_pair.argtypes, lib.ukf_interval_pair.restype = [p, p, i, p, d], None
    lib.ukf_interval_pair_ll.argtypes, lib.ukf_interval_pair_ll.restype = [p, p, i, p, d], d
    lib.ukf_encoder_steps.argtypes = [p, p, p, p, p, p, p, p, d, p, i, d, i]
    lib.ukf_encoder_steps.restype = i
    lib.ukf_propagate.argtypes, lib.ukf_propagate.restype = [p, p, i, p, p, p, d, i, p], None
    lib.ukf_propagate_batch.argtypes = [p, p, i, i, p, p, p, d, i, p]
    lib.ukf_propagate_batch.restype = None
    lib.ukf4_propagate_batch.argtypes = [p, p, i, i, p, p, p, d, i, p]
    lib.ukf4_propagate_batch.restype = None
    lib.mpc_size.argtypes, lib.mpc_size.restype = [p], sz
    lib.mpc_init.argtypes, lib.mpc_init.restype = [p, p], i
    lib.mpc_reset.argtypes, lib.mpc_reset.restype = [p], None
    lib.mpc_step.argtypes, lib.mpc_step.restype = [p, ctypes.c_long, p, p, p], None
    lib.mpc_plan.argtypes, lib.mpc_plan.restype = [p, p, p], i
    lib.mpc_last_instance.argtypes, lib.mpc_last_instance.restype = [p, p, p, p], ctypes.c_long
    lib.mpc_inject_failures.argtypes, lib.mpc_inject_failures.restype = [p, i], None
    lib.est_size.argtypes, lib.est_size.restype = [p], sz
    lib.est_init.argtypes, lib.est_init.restype = [p, p], i
    lib.est_reset.argtypes, lib.est_reset.restype = [p], None
    lib.est_update.argtypes, lib.est_update.restype = [p, ctypes.c_long, p, p, p, i, ctypes.c_long, p], i
    lib.est_x.argtypes, lib.est_x.restype = [p], p
    lib.est_P.argtypes, lib.est_P.restype = [p], p
    lib.est_mode_p.argtypes, lib.est_mode_p.restype = [p], p
    lib.ref_first_order.argtypes = [d, d, d, p, ctypes.c_long, d, p]
    lib.ref_first_order.restype = None
    lib.scara_dyn_inertia.argtypes, lib.scara_dyn_inertia.restype = [d] * 15 + [p], None
    for name in ("scara_inverse_dynamics_batch",):
        getattr(lib, name).argtypes, getattr(lib, name).restype = [p, lg, p, p, p, p, p, p], None
    lib.scara_rhs_batch.argtypes, lib.scara_rhs_batch.restype = [p, lg, p, p, p, d, p, p], None
    lib.scara_jacobian_batch.argtypes, lib.scara_jacobian_batch.restype = [p, lg, p, p], None
    lib.scara_energy_batch.argtypes, lib.scara_energy_batch.restype = [p, lg, p, p], None
    lib.scara_mass_batch.argtypes, lib.scara_mass_batch.restype = [p, lg, p, p], None
    lib.scara_load_batch.argtypes, lib.scara_load_batch.restype = [d, d, lg, p, p, p, p], None
    lib.scara4_load_batch.argtypes, lib.scara4_load_batch.restype = [d, d, lg, p, p], None
    lib.scara4_inertia.argtypes, lib.scara4_inertia.restype = [d] * 17 + [p], None
    lib.scara4_rhs_batch.argtypes, lib.scara4_rhs_batch.restype = [p, lg, p, p, p], None
    lib.scara4_inverse_batch.argtypes, lib.scara4_inverse_batch.restype = [p, lg, p, p, p, p], None
    lib.ident_simulate.argtypes = [p, p, p, lg, d, i, p, p, d, d, i, p, d, d, p, p]
    lib.ident_simulate.restype = lg
