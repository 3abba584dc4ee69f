"""Make the scenario's controller (the only place ``cosim`` names controller classes)."""

from __future__ import annotations

from controller.lti import LtiController, LtiTuning
from controller.model import ScaraParams
from controller.reference import ReferenceTable

from .errors import InputError
from .scenario import Scenario

__all__ = ["make_controller", "controller_fmu_path", "UKF4_SUBSTEPS"]

# The four-axis filter's RK4 sub-steps per 1 ms sample (docs/scara4.md, Its cost): 0.33 ms steps, a third of
# the lift's belt mode's period over 2 pi; 5 as on the two-axis arm costs 40 % more of the sample
UKF4_SUBSTEPS = 3


def controller_fmu_path(scn, file: str):
    """The controller FMU of ``kind: fmu``, a relative path taken from the scenario file's folder; or
    :class:`InputError` naming the path tried and what it was relative to."""
    from pathlib import Path

    given = Path(scn.controller.fmu)
    base = Path(scn.source().get("base_dir") or ".")
    path = given if given.is_absolute() else base / given
    if not path.is_file():
        where = "" if given.is_absolute() else f", relative to the scenario file's folder {base.resolve()}"
        what = "a directory, not an FMU file" if path.is_dir() else "no such file"
        raise InputError(f"{what}: tried {path.resolve()}{where}", file=file, key="controller.fmu")
    return path


def make_controller(
    scn: Scenario,
    ref: ReferenceTable,
    params: ScaraParams,
    file: str = "<scenario>",
    ref_fine: ReferenceTable | None = None,
):
    """The scenario's controller on the controller-rate reference ``ref`` (``ref_fine``: at the plant rate)."""
    c = scn.controller
    if c.kind == "open_loop":
        return _open_loop(scn, file, ref)
    if c.kind == "fmu":
        from .fmu.controller import FmuController

        return FmuController(controller_fmu_path(scn, file), scn, file)
    if c.kind == "lti":
        cfg = c.lti.model_dump()
        notch = cfg["notch_hz"]
        tuning = LtiTuning(**{**cfg, "kp": tuple(cfg["kp"]), "notch_hz": tuple(notch) if isinstance(notch, list)
                              else notch})  # fmt: skip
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
        sen, K = scn.sensors, scn.topology.K
        q = sen.resolution if K == 2 else tuple(sen.resolutions(K))  # the four-axis filter: one per encoder
        more = {} if K == 2 else {"n_sub": UKF4_SUBSTEPS}
        opts = UkfOptions(**u.model_dump(), resolution_rad=q, **more)
    except ValueError as exc:
        raise InputError(str(exc), file=file, key="controller.estimator.ukf") from None
    return UkfEstimator(ref, params, opts, ref_fine=ref_fine)


def _open_loop(scn: Scenario, file: str, ref: ReferenceTable):
    """The scripted voltages: per input a constant, steps or a ramp, then the table's columns over them; with
    ``feedforward`` the reference's ``u*`` added."""
    from pathlib import Path

    from controller.open_loop import OpenLoop, held, ramp

    cfg, K = scn.controller.open_loop, scn.topology.K
    names = [f"u{m}" for m in range(1, K + 1)]
    profiles: list = [0.0] * K
    for name, sig in cfg.u.items():
        if name not in names:
            raise InputError(f"this plant has the inputs {', '.join(names)}", file=file,
                             key=f"controller.open_loop.u.{name}")  # fmt: skip
        i = names.index(name)
        profiles[i] = held(sig.steps) if hasattr(sig, "steps") else ramp(sig.ramp) if hasattr(sig, "ramp") else sig
    if cfg.table:
        import pandas as pd

        base = Path(scn.source().get("base_dir") or ".")
        path = Path(cfg.table) if Path(cfg.table).is_absolute() else base / cfg.table
        key = "controller.open_loop.table"
        try:
            table = pd.read_csv(path)
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read the table ({type(exc).__name__}: {exc})", file=file, key=key,
                             value=str(path)) from None  # fmt: skip
        if "t" not in table.columns or not any(n in table.columns for n in names):
            raise InputError(f"expected a column t and columns of {', '.join(names)}", file=file, key=key,
                             value=str(path))  # fmt: skip
        make = held if cfg.interpolation == "hold" else ramp
        for n in names:
            if n in table.columns:
                profiles[names.index(n)] = make(table[["t", n]].to_numpy(dtype=float))
    return OpenLoop(scn.controller.rate_hz, profiles, offset=ref.u_star if cfg.feedforward else None)
