"""The four-axis SCARA's reference, for now: the arm's motion of the two-axis reference with the lift and the hand
held still (docs/scara4.md, Reference).

The arm's angles, their derivatives and the arm motors' reference are the two-axis reference's (built with the arm's
parameters); the carriage holds ``z*`` with the lift's transmission deflected by the weight it carries, and the hand
holds ``psi*`` with its transmission unloaded. Moving the lift and turning the hand during a move come with their
own profiles.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from fmu_plant.model.scara import ScaraParams
from fmu_plant.model.scara4 import Scara4Params, hold_deflection, lifted_mass

from .model import load_pose4
from .reference import ReferenceTable

__all__ = ["arm_params", "four_axis_reference", "hold_deflection"]  # hold_deflection: the model's, re-exported


def arm_params(p: Scara4Params) -> ScaraParams:
    """The two-axis arm inside the four-axis machine: its parameters, for the arm's part of the reference."""
    names = {f.name for f in dataclasses.fields(ScaraParams)}
    return ScaraParams(**{n: getattr(p, n) for n in names if hasattr(p, n)})


def four_axis_reference(arm: ReferenceTable, p: Scara4Params, z: float = 0.0, psi: float = 0.0) -> ReferenceTable:
    """``arm`` (a two-axis reference) with the carriage held at ``z`` [m] and the hand at ``psi`` [rad]: the joints
    ``[theta1, theta2, z, psi]``, the motors and the 16 states of the four-axis plant, ``u*`` of four motors (the
    lift's holds the weight), and the load's position with the hand at ``psi``."""
    n = len(arm.t)
    const = np.ones(n)
    zeros = np.zeros(n)
    theta = np.column_stack([arm.theta, z * const, psi * const])
    d0 = np.column_stack([arm.dtheta, zeros, zeros])
    d1 = np.column_stack([arm.ddtheta, zeros, zeros])
    theta_m3 = p.n3 * (z / p.screw + hold_deflection(p))
    theta_m = np.column_stack([arm.theta_m, theta_m3 * const, p.n4 * psi * const])
    dtheta_m = np.column_stack([arm.dtheta_m, zeros, zeros])
    ddtheta_m = np.column_stack([arm.ddtheta_m, zeros, zeros])
    u3 = p.screw * lifted_mass(p) * p.g / p.n3 / p.K3  # the lift motor's torque that holds the weight
    u_star = np.column_stack([arm.u_star, u3 * const, zeros])
    x_star = np.concatenate([theta, theta_m, d0, dtheta_m], axis=1)
    pose = load_pose4(x_star, p.L, p.E)
    x_load, y_load = pose[:, 0].copy(), pose[:, 1].copy()
    tau = np.column_stack([arm.tau, zeros, zeros])
    return ReferenceTable(
        dt=arm.dt, t=arm.t, theta=theta, dtheta=d0, ddtheta=d1, tau=tau, theta_m=theta_m, dtheta_m=dtheta_m,
        ddtheta_m=ddtheta_m, u_star=u_star, x_star=x_star, x_load=x_load, y_load=y_load,
    )  # fmt: skip
