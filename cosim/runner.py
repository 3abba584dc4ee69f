"""Assemble a validated scenario into a run: FMU, reference, controller, master, results."""

from __future__ import annotations

import functools
import hashlib
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controller.model import ParameterError, ScaraParams
from controller.reference import Pose, ReferenceTable, Trajectory, polar_to_joint

from . import precompute
from .budget import check_run
from .cache import precompute_limit_mb
from .errors import InputError
from .fmu.plant import FmuPlant, PlantError
from .master import Recording, simulate
from .scenario import Scenario, plant_model
from .sensors import Encoder

__all__ = [
    "RunContext",
    "prepare",
    "instantiate",
    "execute",
    "loop_options",
    "nominal_params",
    "make_trajectory",
    "resolve_fmu",
    "run_scenario",
    "controller_for",
]


def nominal_params(scn: Scenario, file: str = "<scenario>") -> ScaraParams:
    """The controller's nominal model: the plant model's nominal parameters (docs/model.md) plus
    ``controller.model.parameters``.

    It does not follow ``plant.parameters``: a plant change the controller is
    not told about is model-plant mismatch, which is what robustness studies need.
    """
    cls = plant_model(scn).params
    try:
        return cls().replace(**scn.controller.model.parameters)
    except ParameterError as exc:
        raise InputError(str(exc), file=file, key="controller.model.parameters") from None


def make_trajectory(scn: Scenario, params: ScaraParams, file: str = "<scenario>") -> Trajectory:
    tr = scn.trajectory
    if tr.kind == "extend_retract":
        return Trajectory.extend_retract(
            math.radians(tr.alpha_retracted_deg),
            math.radians(tr.alpha_extended_deg),
            math.radians(tr.phi_deg),
            tr.move_s,
            tr.dwell_s,
        )
    if tr.kind == "segments":
        poses = [Pose(0.0, *_arm_pose(tr.start, params, file, "trajectory.start"))]
        for i, (seg, (_, t)) in enumerate(zip(tr.segments, tr.spans().values(), strict=True)):
            pose = _arm_pose(seg, params, file, f"trajectory.segments[{i}]") if seg.arm_given else None
            poses.append(Pose(t, *(pose or (poses[-1].theta1, poses[-1].theta2))))
        return Trajectory(poses)
    return Trajectory([Pose(pt.t, *_arm_pose(pt, params, file, f"trajectory.points[{i}]"))
                       for i, pt in enumerate(tr.points)])  # fmt: skip


def _arm_pose(pt, params, file: str, key: str) -> tuple[float, float]:
    """The joint angles of a waypoint, a start or a segment's target, given as joints or as the load's polar
    position."""
    if getattr(pt, "R", None) is not None:
        try:
            return polar_to_joint(pt.R, math.radians(pt.phi_deg), params)
        except ValueError as exc:
            raise InputError(str(exc), file=file, key=f"{key}.R") from None
    return math.radians(pt.theta1_deg), math.radians(pt.theta2_deg)


def axis_profiles(scn: Scenario):
    """The lift's and the hand's profiles (:class:`controller.reference4.AxisProfile`): held at 0 but for a
    segments trajectory's moves."""
    from controller.reference4 import AxisProfile

    tr = scn.trajectory
    if tr.kind != "segments":
        return AxisProfile.held(0.0), AxisProfile.held(0.0)
    z, psi = [(0.0, tr.start.z)], [(0.0, math.radians(tr.start.psi_deg))]
    for seg, (_, t) in zip(tr.segments, tr.spans().values(), strict=True):
        z.append((t, z[-1][1] if seg.z is None else seg.z))
        psi.append((t, psi[-1][1] if seg.psi_deg is None else math.radians(seg.psi_deg)))
    return AxisProfile(tuple(z)), AxisProfile(tuple(psi))


def resolve_fmu(scn: Scenario, base_dir: Path, file: str = "<scenario>", notify=None) -> Path:
    """The FMU file: the built-in one (built on demand, ``notify`` told first) or a path relative to the
    scenario."""
    if scn.plant.fmu == "builtin" or scn.plant.fmu.startswith("builtin:"):
        from fmu_plant.build import BuildError, build_fmu

        variant = scn.plant.fmu.partition(":")[2] or "builtin"
        try:
            return build_fmu(fmi=scn.plant.fmi, variant=variant, model=scn.plant.model, notify=notify)
        except (BuildError, ValueError) as exc:
            raise InputError(str(exc).splitlines()[0], file=file, key="plant.fmu") from None
    path = Path(scn.plant.fmu)
    if not path.is_absolute():
        path = base_dir / path
    if not path.is_file():
        raise InputError(f"FMU file not found: {path}", file=file, key="plant.fmu")
    return path


_PAD_CTRL = 64  # controller samples past the end: prediction horizons read ahead


def references(scn: Scenario, params, file: str = "<scenario>") -> tuple[ReferenceTable, ReferenceTable]:
    """The reference at the plant rate and at the controller rate, padded past the end of the run (for the
    four-axis machine: every axis's profile on its equations, ``controller.reference4``)."""
    arm = params
    if scn.plant.model == "scara4":
        from controller.reference4 import arm_params

        arm = arm_params(params)
    try:
        traj = make_trajectory(scn, arm, file)
    except ValueError as exc:  # e.g. waypoint times that collapse in floating point
        raise InputError(str(exc), file=file, key="trajectory") from None
    n = scn.n_ticks + 1 + _PAD_CTRL * scn.ratio
    if scn.plant.model == "scara4":
        from controller.reference4 import Trajectory4

        ref_plant = precompute.reference4(Trajectory4(traj, *axis_profiles(scn)), params, scn.plant.step, n)
    else:
        ref_plant = precompute.reference(traj, arm, scn.plant.step, n)
    return ref_plant, ref_plant.every(scn.ratio)


@dataclass
class RunContext:
    """Everything prepared before the loop (the ``precompute`` phase)."""

    scn: Scenario
    file: str
    fmu_path: Path
    params: ScaraParams
    ref_plant: ReferenceTable  # plant rate, padded
    ref_ctrl: ReferenceTable  # controller rate, padded
    plant: FmuPlant
    controller: object
    encoder: Encoder
    precompute_s: float
    fmu_sha256: str
    start: dict  # start values that put the plant at x*(0)


def prepare(scn: Scenario, base_dir: Path, file: str = "<scenario>", notify=None) -> RunContext:
    """Check the FMU, build the reference, instantiate the plant at ``x*(0)`` and make the controller.

    ``notify(message)``: told of slow one-off steps before they start (compiling kernels).
    Every check against the FMU comes before the first costly step.
    """
    from .controllers import controller_fmu_path, make_controller

    t0 = time.perf_counter()
    check_run(scn, file=file)  # the budget, and the memory available
    precompute_limit_mb()  # a bad cap is bad input, said now rather than at the first cache write
    _start_library_build(notify)  # compiles while the plant FMU builds and the reference is computed
    fmu_path = resolve_fmu(scn, base_dir, file, notify)
    if scn.controller.kind == "fmu":
        controller_fmu_path(scn, file)  # before the reference and the precompute
    model = plant_model(scn)
    names = model.inputs + model.state_names
    for contract in list(scn.plant.variables) + list(scn.plant.scale):
        if contract not in names:
            key = "plant.variables" if contract in scn.plant.variables else "plant.scale"
            raise InputError(f"expected a contract name ({', '.join(names)})", file=file, key=f"{key}.{contract}")
    _preflight(fmu_path, scn, file)
    params = nominal_params(scn, file)
    ref_plant, ref_ctrl = references(scn, params, file)
    full_state = scn.controller.kind == "mpc" and scn.controller.estimator.kind == "full_state"
    plant = FmuPlant(fmu_path, mapping=scn.plant.variables, full_state=full_state, scale=scn.plant.scale, model=model)
    try:
        start = _initial_state(plant, scn, ref_plant.x_star[0], file)
        controller = make_controller(scn, ref_ctrl, params, file, ref_fine=ref_plant)
    except BaseException:
        plant.terminate()
        raise
    encoder = encoder_of(scn)
    sha = hashlib.sha256(fmu_path.read_bytes()).hexdigest()
    return RunContext(
        scn,
        file,
        fmu_path,
        params,
        ref_plant,
        ref_ctrl,
        plant,
        controller,
        encoder,
        time.perf_counter() - t0,
        sha,
        start,
    )


def encoder_of(scn: Scenario) -> Encoder:
    """The scenario's encoders: one model for all motors, or one per motor where they differ."""
    sen, K = scn.sensors, scn.topology.K
    if sen.uniform:
        return Encoder(sen.resolution, sen.zero_offset)
    return Encoder(sen.resolutions(K), sen.zero_offsets(K))


def _start_library_build(notify) -> None:
    """Build the controller's C library in the background if it is not cached (a first run after an install or
    an edit of it), and say so first."""
    from controller.clib import build_in_background, is_built

    if not is_built():
        if notify is not None:
            notify("building the controller's C library (first run after an install or an edit only: a few seconds)")
        build_in_background()


def instantiate(ctx: RunContext) -> None:
    """Instantiate and initialise the plant at ``x*(0)`` (in the supervised process when isolated)."""
    try:
        ctx.plant.instantiate(parameters=ctx.scn.plant.parameters, start=ctx.start)
    except PlantError as exc:  # before the run starts: the FMU is bad input
        raise InputError(str(exc), file=ctx.file, key="plant.fmu") from None


_CHECKED: dict[tuple, list] = {}


def _preflight(fmu_path: Path, scn: Scenario, file: str) -> None:
    """The structural pre-flight checks (no validation, no smoke run); the first failure refuses the run."""
    from .fmu.preflight import preflight

    key = (
        str(fmu_path),
        fmu_path.stat().st_mtime_ns,
        repr(scn.plant),
        scn.controller.kind,
        scn.controller.estimator.kind if scn.controller.estimator else None,
    )
    if key not in _CHECKED:  # sweeps run many scenarios on one FMU: check it once per process
        _CHECKED[key] = preflight(fmu_path, scn, smoke=False, validate=False)
    if any(c.name == "controller FMU" for c in _CHECKED[key]):
        raise InputError("a controller FMU, not a plant: run it as controller: {kind: fmu, fmu: ...}", file=file,
                         key="plant.fmu", value=str(fmu_path))  # fmt: skip
    for c in _CHECKED[key]:
        if c.status == "FAIL":
            raise InputError(
                f"pre-flight check '{c.name}' failed: {c.detail} (run cosim check-fmu for all checks)",
                file=file,
                key="plant.parameters" if c.name == "plant.parameters" else "plant.fmu",
            )


def _initial_state(plant: FmuPlant, scn: Scenario, x0: np.ndarray, file: str) -> dict[str, float]:
    """Start values that put the plant at ``x*(0)`` (the plant contract, docs/vendor-fmus.md)."""
    start = {}
    outputs, n_pos = plant.output_names, len(plant.model.positions)
    for i, contract in enumerate(outputs):
        fmu_name = plant.mapping[contract]
        v = plant.by_name.get(fmu_name)
        if v is None:
            continue
        if contract in scn.plant.initial:
            continue
        if getattr(v, "initial", None) == "exact" or v.causality in ("parameter", "input"):
            start[contract] = float(x0[i])
        elif i < n_pos or x0[i] != 0.0:
            raise InputError(
                f"output {fmu_name!r} cannot take a start value (initial={v.initial!r}); name a parameter "
                f"that sets it under plant.initial.{contract}",
                file=file,
                key=f"plant.initial.{contract}",
            )
    for contract, param in scn.plant.initial.items():
        if contract not in outputs:
            raise InputError(f"expected one of {', '.join(outputs)}", file=file, key=f"plant.initial.{contract}")
        if param not in plant.by_name:
            raise InputError(f"the FMU has no parameter {param!r}", file=file, key=f"plant.initial.{contract}")
        start[f"__param__{param}"] = float(x0[outputs.index(contract)])
    return start


def loop_options(ctx: RunContext) -> dict:
    """The keyword arguments of :func:`cosim.master.simulate` for this run."""
    scn = ctx.scn
    return dict(
        n_ticks=scn.n_ticks,
        dt=scn.plant.step,
        ratio=scn.ratio,
        full_state=ctx.plant.mapping is not None
        and scn.controller.kind == "mpc"
        and scn.controller.estimator.kind == "full_state",
        topology=scn.topology,
        fatal_sharing_violation=scn.options.fatal_sharing_violation,
        command_delay=scn.controller.command_delay,
        hold_on_overrun=scn.options.hold_on_overrun,
        label=scn.name,
    )


def _spare_core() -> bool:
    """True when a core beyond the loop's is idle: the processes running now (``/proc/loadavg``'s count, this
    one included) leave one free. A sweep's busy workers leave none; the 1-minute load average, read where
    that count is not, lags by a minute and on a virtual machine often stays above 1 at rest."""
    import os

    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    if cores < 2:
        return False
    try:
        with open("/proc/loadavg") as f:
            running = int(f.read().split()[3].split("/")[0])
        return running <= cores - 1
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.getloadavg()[0] <= cores - 1.5
    except OSError:
        return False


_preloaded = False


def _preload_results(figures: bool = False) -> None:
    """Import what writing the results needs (pandas, pyarrow; matplotlib when the figures are drawn now:
    about 1 s) while the supervised child runs the loop on the other core, instead of before or after it
    (``cosim.api`` and the results' modules import pandas only when they make a table)."""
    if figures:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401
    import pandas  # noqa: F401
    import pyarrow.parquet  # noqa: F401

    from .results import files, report  # noqa: F401

    global _preloaded
    _preloaded = True


def execute(ctx: RunContext, progress: bool = False, figures: bool = False) -> Recording:
    """Instantiate the plant and run the loop; the plant is freed afterwards whatever happens.

    With ``options.isolate`` (the default) both happen in a supervised child process
    (:mod:`cosim.fmu.isolation`): a crash or a hang of the FMU costs only the run.
    """
    if ctx.scn.options.isolate:
        from .fmu.isolation import execute_isolated

        # importing what writing the results needs takes about 1 s: on the other core while the loop runs
        # when one is idle, else before the loop, so that it never lands in the loop's step times
        spare = not _preloaded and _spare_core()
        preload = functools.partial(_preload_results, figures)
        if not spare and not _preloaded:
            preload()
        return execute_isolated(
            ctx, instantiate, loop_options(ctx), progress=progress, while_waiting=preload if spare else None
        )
    try:
        instantiate(ctx)
        return simulate(ctx.plant, ctx.controller, ctx.encoder, progress=progress, **loop_options(ctx))
    finally:
        ctx.plant.terminate()


def run_scenario(scn: Scenario, progress: bool = False, notify=None, wall_start: float | None = None,
                 figures: bool = False):  # fmt: skip
    """Prepare and run a validated scenario; its :class:`~cosim.results.run.Run`, in memory (nothing written).

    A run that fails midway is returned with ``status == "aborted"`` and everything recorded up to
    the failure; bad input raises :class:`~cosim.errors.InputError` before anything runs.
    """
    from .results.run import Run

    wall_start = time.perf_counter() if wall_start is None else wall_start
    src = scn.source()
    base = Path(src.get("base_dir") or Path.cwd())
    ctx = prepare(scn, base, src.get("file") or "<scenario>", notify=notify)
    rec = execute(ctx, progress=progress, figures=figures)
    return Run.from_recording(ctx, rec, wall_start)


def controller_for(scn: Scenario):
    """The scenario's controller alone, on its precomputed reference (no plant FMU is touched).

    Its ``reference`` attribute is that reference at the controller's rate (a
    :class:`controller.reference.ReferenceTable`).
    """
    from .controllers import make_controller

    file = scn.source().get("file") or "<scenario>"
    params = nominal_params(scn, file)
    ref_plant, ref_ctrl = references(scn, params, file)
    ctrl = make_controller(scn, ref_ctrl, params, file, ref_fine=ref_plant)
    ctrl.reference = ref_ctrl  # what a user steps it along: theta_m*, u*, x* at the controller's rate
    return ctrl
