"""The four-axis SCARA's reference: every axis on its own profile, and the exact ``x*``, ``u*`` of the whole
machine (docs/scara4.md, The reference).

A :class:`Trajectory4` is the arm's joint trajectory (:class:`controller.reference.Trajectory`) with a profile
each for the lift ``z`` and the hand ``psi``: values at given times joined by the same ``S9`` moves. For it,
:func:`build_reference4` computes ``x*(t)``, ``u*(t)`` with ``dx* = f(x*) + B(x*) u*`` without friction, as the
two-axis reference does, on the four-axis equations:

1. the hand's transmission torque ``tau4`` is row 3 of ``Ma a + h`` (it does not involve motor 4: ``M34 = 0``);
2. every deflection solves ``d delta' + k delta = tau`` (:func:`controller.reference.deflection`), so that
   ``theta_m4* = n4 (psi* + delta4)`` and with its acceleration the arm's torques ``tau1``, ``tau2`` and motor 4's
   follow from rows 1, 2 and 4;
3. the lift's ``tau3 = p ((m_z + J_s / p^2) z'' + m_z g)``, with ``theta_m3* = n3 (z* / p + delta3)``;
4. ``u*_i = (Jm_i theta_mi'' + tau_i / n_i + bm_i theta_mi') / K_i`` for motors 1-3, and motor 4's from its row.

The torques' time derivatives (for the deflections' second derivatives) are taken on the fine grid by central
differences (``np.gradient``): the grid is 20 times finer than the plant step.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from fmu_plant.model.scara import ScaraParams
from fmu_plant.model.scara4 import Scara4Params, hold_deflection, lifted_mass

from .model import load_pose4
from .model4 import Scara4Model
from .reference import TINY, ReferenceTable, Trajectory, deflection, s9

__all__ = ["arm_params", "AxisProfile", "Trajectory4", "build_reference4", "hold_deflection", "lifted_mass"]


def arm_params(p: Scara4Params) -> ScaraParams:
    """The two-axis arm inside the four-axis machine: its parameters (for the arm's reach and poses)."""
    names = {f.name for f in dataclasses.fields(ScaraParams)}
    return ScaraParams(**{n: getattr(p, n) for n in names if hasattr(p, n)})


@dataclass(frozen=True)
class AxisProfile:
    """One axis's values at increasing times, joined by ``S9`` moves; held before the first and after the last."""

    knots: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if not self.knots:
            raise ValueError("a profile needs at least one knot")
        ts = [t for t, _ in self.knots]
        if any(not b > a for a, b in zip(ts, ts[1:], strict=False)):
            raise ValueError(f"profile times must increase strictly: {ts}")

    @classmethod
    def held(cls, value: float) -> AxisProfile:
        return cls(((0.0, float(value)),))

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The value and its first three time derivatives at ``t``."""
        t = np.asarray(t, dtype=float)
        out = [np.full(t.shape, self.knots[0][1]), np.zeros(t.shape), np.zeros(t.shape), np.zeros(t.shape)]
        for (t0, v0), (t1, v1) in zip(self.knots, self.knots[1:], strict=False):
            if v1 == v0:
                continue
            T, dv = t1 - t0, v1 - v0
            tau = (t - t0) / T
            out[0] = np.where(tau >= 1.0, v1, out[0])
            inside = (tau > 0.0) & (tau < 1.0)
            for k in range(4):
                val = (v0 if k == 0 else 0.0) + dv * s9(tau[inside], k) / T**k
                out[k][inside] = val
        return out[0], out[1], out[2], out[3]


@dataclass(frozen=True)
class Trajectory4:
    """The arm's joint trajectory and the lift's and the hand's profiles [s, rad, m]."""

    arm: Trajectory
    z: AxisProfile
    psi: AxisProfile

    def joint(self, t: np.ndarray) -> list[np.ndarray]:
        """``[theta1, theta2, z, psi]`` and their first three derivatives, each ``(len(t), 4)``."""
        arm = self.arm.joint(t)
        z, psi = self.z.at(t), self.psi.at(t)
        return [np.column_stack([arm[k], z[k], psi[k]]) for k in range(4)]

    def key(self) -> dict:
        """What identifies it (for the precompute cache)."""
        return {"arm": [[p.t, p.theta1, p.theta2] for p in self.arm.poses], "z": self.z.knots,
                "psi": self.psi.knots}  # fmt: skip


def build_reference4(traj: Trajectory4, p: Scara4Params, dt: float, n_samples: int, fine: int = 20) -> ReferenceTable:
    """Sample the exact ``x*``, ``u*`` of ``traj`` on the four-axis machine at ``t = i dt``, ``i < n_samples``.

    Returns a :class:`controller.reference.ReferenceTable` with ``theta`` = ``[theta1, theta2, z, psi]``, the four
    motors, the 16 states and the load's ``x``, ``y``.
    """
    if min(p.d1, p.d2, p.d3, p.d4) <= 0:
        raise ValueError("the reference needs transmission damping d1 .. d4 > 0")
    model = Scara4Model(p)
    h = dt / fine
    tf = np.arange((n_samples - 1) * fine + 1) * h
    q, w, a, _ = traj.joint(tf)
    n, k, d = p.n, np.array([p.k1, p.k2, p.k3, p.k4]), np.array([p.d1, p.d2, p.d3, p.d4])
    Jm, bm = np.array([p.Jm1, p.Jm2, p.Jm3, p.Jm4]), np.array([p.bm1, p.bm2, p.bm3, p.bm4])
    # the transmission's joint-side angle: the arm angles, the screw's angle z / p, the hand's psi
    side = np.array([1.0, 1.0, 1.0 / p.screw, 1.0])
    qs, ws, as_ = q * side, w * side, a * side
    blk = [0, 1, 3]  # theta1, theta2, psi: the coupled block's joints
    zero = np.zeros((len(tf), 1))
    # 1. the hand's torque: row 3 of Ma a + h needs no motor-4 terms (M34 = 0, h3 free of its rate)
    tau = np.zeros((len(tf), 4))
    tau[:, 3] = model.block_forces(np.hstack([q[:, blk], zero]), np.hstack([w[:, blk], zero]),
                                   np.hstack([a[:, blk], zero]))[:, 2]  # fmt: skip
    # 3. the lift: the screw carries the lifted mass's inertia and weight
    tau[:, 2] = p.screw * ((lifted_mass(p) + p.J_s / p.screw**2) * a[:, 2] + lifted_mass(p) * p.g)
    delta, ddelta, dddelta = (np.zeros((len(tf), 4)) for _ in range(3))

    def deflect(i: int) -> None:
        delta[:, i] = deflection(tau[:, i], k[i], d[i], h)
        ddelta[:, i] = (tau[:, i] - k[i] * delta[:, i]) / d[i]
        dddelta[:, i] = (np.gradient(tau[:, i], h) - k[i] * ddelta[:, i]) / d[i]

    deflect(3)
    deflect(2)
    # 2. motor 4's motion known, rows 1, 2 and 4 give the arm's torques and motor 4's
    m4 = [n[3] * (qs[:, 3] + delta[:, 3]), n[3] * (ws[:, 3] + ddelta[:, 3]), n[3] * (as_[:, 3] + dddelta[:, 3])]
    Q = model.block_forces(np.column_stack([q[:, blk], m4[0]]), np.column_stack([w[:, blk], m4[1]]),
                           np.column_stack([a[:, blk], m4[2]]))  # fmt: skip
    tau[:, 0], tau[:, 1] = Q[:, 0], Q[:, 1]
    deflect(0)
    deflect(1)
    sl = slice(None, None, fine)
    q, w, a, tau, delta, ddelta, dddelta, qs, ws, as_, Q = (
        v[sl] for v in (q, w, a, tau, delta, ddelta, dddelta, qs, ws, as_, Q)
    )
    theta_m = n * (qs + delta)
    dtheta_m = n * (ws + ddelta)
    ddtheta_m = n * (as_ + dddelta)
    u_star = (Jm * ddtheta_m + tau / n + bm * dtheta_m) / p.K
    u_star[:, 3] = (Q[:, 3] + tau[:, 3] / n[3] + bm[3] * dtheta_m[:, 3]) / p.K4
    x_star = np.concatenate([q, theta_m, w, dtheta_m], axis=1)
    pose = load_pose4(x_star, p.L, p.E)
    arrays = {"theta": q, "dtheta": w, "ddtheta": a, "tau": tau, "theta_m": theta_m, "dtheta_m": dtheta_m}
    arrays.update(ddtheta_m=ddtheta_m, u_star=u_star, x_star=x_star, x_load=pose[:, 0].copy(),
                  y_load=pose[:, 1].copy())  # fmt: skip
    for v in arrays.values():
        v[np.abs(v) < TINY] = 0.0  # subnormal numbers slow every solver that reads them (reference.py)
    return ReferenceTable(dt=dt, t=np.arange(n_samples) * dt, **arrays)
