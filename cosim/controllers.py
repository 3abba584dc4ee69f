"""Make the scenario's controller (the only place ``cosim`` names controller classes)."""

from __future__ import annotations

from controller.lti import LtiController, LtiTuning
from controller.model import ScaraParams
from controller.reference import ReferenceTable

from .errors import InputError
from .scenario import Scenario

__all__ = ["make_controller"]


def make_controller(
    scn: Scenario,
    ref: ReferenceTable,
    params: ScaraParams,
    file: str = "<scenario>",
    ref_fine: ReferenceTable | None = None,
):
    """The scenario's controller on the controller-rate reference ``ref`` (``ref_fine``: at the plant rate)."""
    c = scn.controller
    if c.kind == "fmu":
        from pathlib import Path

        from .fmu.controller import FmuController

        base = Path(scn.source().get("base_dir") or ".")
        path = Path(c.fmu) if Path(c.fmu).is_absolute() else base / c.fmu
        if not path.is_file():
            raise InputError("no such file", file=file, key="controller.fmu", value=c.fmu)
        return FmuController(path, scn, file)
    if c.kind == "lti":
        cfg = c.lti.model_dump()
        tuning = LtiTuning(**{**cfg, "kp": tuple(cfg["kp"])})
        return LtiController(ref, tuning, topology=scn.topology, u_limits=(params.u_m, params.u_M))
    from controller.mpc import FullStateEstimator, MpcController
    from controller.mpc_data import MpcOptions

    try:
        m = c.mpc.model_dump()
        weights = {name: tuple(m[name]) for name in ("Q", "P", "R", "Q_arm")}
        opts = MpcOptions(**{**m, **weights}, topology=scn.topology)
    except ValueError as exc:
        raise InputError(str(exc), file=file, key="controller.mpc") from None
    n_samples = scn.n_ticks // scn.ratio + 1
    estimator = FullStateEstimator() if c.estimator.kind == "full_state" else _ukf(scn, ref, params, file, ref_fine)
    from .precompute import mpc_data

    try:
        data = mpc_data(ref, params, opts, n_samples)
        return MpcController(ref, params, opts, n_samples, estimator, data=data)
    except ValueError as exc:  # e.g. an MIQP solver that is not installed
        raise InputError(str(exc), file=file, key="controller.mpc.solver") from None


def _ukf(scn: Scenario, ref: ReferenceTable, params: ScaraParams, file: str, ref_fine: ReferenceTable | None = None):
    from controller.ukf import UkfEstimator, UkfOptions

    u = scn.controller.estimator.ukf
    try:
        opts = UkfOptions(**u.model_dump(), resolution_rad=scn.sensors.resolution)
    except ValueError as exc:
        raise InputError(str(exc), file=file, key="controller.estimator.ukf") from None
    return UkfEstimator(ref, params, opts, ref_fine=ref_fine)
