"""The data file of an exported controller (``csrc/ctrl.h``): every precomputed array of a controller object,
by name, in the layout the C reads (``ctrl_open``)."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

__all__ = ["write_data", "KINDS"]

KINDS = {"mpc": 0, "lti": 1}
MAGIC = b"SCTRL001"
_TYPES = {np.dtype(np.float64): 0, np.dtype(np.int32): 1, np.dtype(np.int8): 2, np.dtype(np.uint8): 3}


def _records(controller, ratio: int, step: float, q: float, zero_offset: float) -> dict[str, np.ndarray]:
    from .lti import LtiController
    from .mpc import MpcController

    topo = controller.topology
    t = topo.to_c()
    rec: dict[str, np.ndarray] = {
        "n_motors": np.array([topo.K], np.int32),
        "ratio": np.array([ratio], np.int32),
        "plant_step": np.array([step]),
        "encoder.q": np.atleast_1d(np.asarray(q, float)),  # one for every encoder, or one per motor
        "encoder.zero_offset": np.atleast_1d(np.asarray(zero_offset, float)),
        # the service topology as controller.topology fills its C mirror (csrc/topology.h)
        "topo.dims": np.array([t.K, t.n_amp, t.n_pat], np.int32),
        "topo.amp_of": np.array(t.amp_of[: t.K], np.int32),
        "topo.size": np.array(t.size[: t.n_amp], np.int32),
        "topo.served": np.array(t.served[: t.n_pat * t.K], np.int8),
        "topo.successor": np.array(t.successor[: t.n_pat], np.int32),
    }
    if isinstance(controller, MpcController):
        cm, est = controller.compiled, getattr(controller.estimator, "kf", None)
        if cm is None or not hasattr(est, "setup"):
            raise ValueError("only the MPC with backend fast and its UKF with impl compiled can be exported")
        s, e = cm.setup, est.setup
        rec["kind"] = np.array([KINDS["mpc"]], np.int32)
        dims = [s.nx, s.nu, s.ny, s.N, s.Ns, s.velocity, s.full, s.first_pattern]
        rec["mpc.dims"] = np.array(dims, np.int32)
        rec["mpc.n_samples"] = np.array([float(s.n_samples)])
        rec["mpc.u_range"] = np.array([s.u_min, s.u_max])
        for name, a in cm.arrays.items():
            rec[f"mpc.{name}"] = a
        rec["mpc.quiet"] = cm.quiet.astype(np.uint8)
        if cm.dither is not None:
            rec["mpc.dither"] = cm.dither
            rec["mpc.still"] = cm.still.astype(np.uint8)
        rec["est.dims"] = np.array([e.nz, e.n_sub, e.encoder_rate, e.interval], np.int32)
        rec["est.scalars"] = np.array([e.scale, e.Ts, e.dt_fine, e.q])
        if e.imm:  # the IMM over the motors' held and free modes: its transition probabilities
            rec["est.imm"] = np.array([e.imm_stick, e.imm_release])
        for name, a in est.arrays.items():
            rec[f"est.{name}"] = a
        o, prm = controller.estimator.opts, controller.estimator.params
        four = topo.K == 4
        for name, a in est.model.records().items():  # the process model, field by field (ctrl.c reads them)
            rec[f"est.model4.{name}" if four else f"est.model.{name}"] = a
        arm = -1.0 if o.arm_process_std is None else o.arm_process_std  # < 0: process_std / n
        rec["est.noise"] = np.array([o.process_std, arm, o.disturbance_std, o.r_scale])
        rec["est.gear"] = np.array(prm.n, float)  # the process model's reductions, motor by motor
        if four:  # each joint per joint-side radian: the lift's is z = p theta (controller.ukf.noise_matrices4)
            rec["est.side"] = np.array([1.0, 1.0, prm.screw, 1.0])
    elif isinstance(controller, LtiController):
        rec["kind"] = np.array([KINDS["lti"]], np.int32)
        n, k = len(controller.loops), len(controller.loops[0].bl)
        rec["lti.dims"] = np.array([n, k], np.int32)
        rec["lti.b"] = np.array([loop.bl for loop in controller.loops], float).ravel()
        rec["lti.a"] = np.array([loop.al for loop in controller.loops], float).ravel()
        rec["lti.u_range"] = np.array(controller.u_limits, float)
        rec["lti.theta_m"] = np.ascontiguousarray(controller.ref.theta_m, dtype=float)
        rec["lti.u_star"] = np.ascontiguousarray(controller.ref.u_star, dtype=float)
    else:
        raise ValueError(f"cannot export a {type(controller).__name__}")
    return rec


def write_data(path, controller, ratio: int, step: float, q: float, zero_offset: float = 0.0, info=()) -> Path:
    """Write ``controller``'s data file: its arrays, the plant steps per controller sample ``ratio``, the plant step
    ``step`` [s] every communication step must equal, and the encoder (``q`` [rad], ``zero_offset`` [rad]);
    ``info``: values readable as the FMU's settings (``info0``, ...)."""
    rec = _records(controller, ratio, step, q, zero_offset)
    for i, v in enumerate(info):
        rec[f"info{i}"] = np.array([float(v)])
    path = Path(path)
    with open(path, "wb") as f:
        f.write(MAGIC)
        for name, a in rec.items():
            a = np.ascontiguousarray(a)
            if a.dtype not in _TYPES or len(name) >= 32:
                raise ValueError(f"controller data: {name} ({a.dtype}) cannot be written")
            data = a.astype(a.dtype.newbyteorder("<"), copy=False).tobytes()
            f.write(name.encode().ljust(32, b"\0") + struct.pack("<iiq", _TYPES[a.dtype], 0, a.size))
            f.write(data + b"\0" * (-len(data) % 8))
    return path
