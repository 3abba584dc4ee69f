"""``cosim identify``: run the experiments on the plant, save their data, fit the model, judge the intervals."""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..runner import controller_for, nominal_params, resolve_fmu
from ..scenario import Scenario
from ..scenario_identify import BREAKAWAY
from .breakaway import BreakawayResult, analyse, phases_for, run_breakaway
from .experiments import ExperimentData, excitation, experiment_scenario, load_data, run_experiment, save_data
from .fit import Experiment, FitResult, fit

__all__ = ["Identification", "identify_scenario", "poorly_identified", "experiments_for", "read_data",
           "RESOLUTION_FLOOR"]  # fmt: skip

# An interval is judged against its estimate, or against this where the estimate is smaller: an empty
# gripper (payload 0 kg) has no relative accuracy, only an absolute one.
RESOLUTION_FLOOR = {"M_L": 0.05}


@dataclass
class Identification:
    """What ``cosim identify`` found: the fit, the raw data, and the verdict.

    ``status``: ``"identified"`` (every interval within the tolerance), ``"poorly identified"`` (``poor``
    names the parameters), or ``"aborted"`` (an experiment failed: ``error``; its data up to the failure are
    kept). ``exit_code`` is the command's: 0, 1, 3.
    """

    scenario: Scenario
    data: list[ExperimentData]
    result: FitResult | None
    poor: list[str]
    status: str
    error: str | None
    fmu_sha256: str
    experiments_s: float
    wall_s: float
    experiments: list[Experiment] = field(default_factory=list, repr=False)  # what the fit simulated
    breakaway: BreakawayResult | None = None  # the stiction, from identify.breakaway

    @property
    def exit_code(self) -> int:
        return {"identified": 0, "poorly identified": 1}.get(self.status, 3)

    @property
    def parameters(self) -> dict[str, float]:
        """The estimates, as ``controller.model.parameters`` takes them (the breakaway's ``stiction_ratio``
        with the fit's)."""
        out = dict(self.result.estimate) if self.result else {}
        if self.breakaway is not None and np.isfinite(self.breakaway.stiction_ratio):
            out["stiction_ratio"] = max(1.0, float(self.breakaway.stiction_ratio))
        return out

    def overlay(self) -> dict:
        """``identified.yaml``'s content: an overlay of the controller's model."""
        return {"controller": {"model": {"parameters": {k: float(f"{v:.6g}") for k, v in self.parameters.items()}}}}


def poorly_identified(result: FitResult, tolerance: float) -> list[str]:
    """The parameters whose 95 % interval reaches further than ``tolerance`` of their estimate."""
    poor = []
    for name in result.names:
        est = result.estimate[name]
        lo, hi = result.interval[name]
        half = 0.5 * (hi - lo)
        if not (half <= tolerance * max(abs(est), RESOLUTION_FLOOR.get(name, 0.0))):
            poor.append(name)
    return poor


def experiments_for(scn: Scenario, data: list[ExperimentData], file: str) -> list[Experiment]:
    """The fit's view of each experiment: its data, and its LTI on its reference, rebuilt from the scenario."""
    by_name = {e.name: e for e in scn.identify.experiments}
    out = []
    for d in data:
        if d.name == BREAKAWAY:  # not a loop the fit simulates (.breakaway reads it)
            continue
        exp = by_name[d.name]
        escn = experiment_scenario(scn, exp, file)
        lti = controller_for(escn)
        n = len(d.y)
        out.append(
            Experiment(
                d.name, d.dt, d.y, d.u, lti, lti.reference.x_star[0].copy(), excitation(exp, n, d.dt),
                escn.sensors.resolution, escn.sensors.zero_offset,
            )
        )  # fmt: skip
    return out


def experiment_names(scn: Scenario) -> list[str]:
    """The experiments an identification of ``scn`` runs, in order (the breakaway's last)."""
    names = [e.name for e in scn.identify.experiments]
    return names + [BREAKAWAY] if scn.identify.breakaway is not None else names


def read_data(scn: Scenario, path: Path) -> tuple[list[ExperimentData], dict]:
    """Saved experiment data that fit the scenario's ``identify:`` section, or :class:`InputError` (``--data``)."""
    data, meta = load_data(path)
    _check_data(scn, data, path)
    return data, meta


def _check_data(scn: Scenario, data: list[ExperimentData], path: Path) -> None:
    want = experiment_names(scn)
    have = [d.name for d in data]
    if have != want:
        hint = (" (saved without the breakaway experiment: refit with --set identify.breakaway=null)"
                if want[-1:] == [BREAKAWAY] and have == want[:-1] else "")  # fmt: skip
        raise InputError(f"holds the experiments {have}, the scenario's identify section has {want}{hint}",
                         file=str(path), key="--data")  # fmt: skip
    if abs(data[0].dt - scn.plant.step) > 1e-12:
        raise InputError(f"recorded at a step of {data[0].dt:g} s, the scenario's plant.step is {scn.plant.step:g}",
                         file=str(path), key="--data")  # fmt: skip
    lengths = [round(e.duration / data[0].dt) + 1 for e in scn.identify.experiments]
    if scn.identify.breakaway is not None:
        lengths.append(phases_for(scn)[1] + 1)
    for d, n in zip(data, lengths, strict=True):
        if d.error is None and len(d.y) != n:
            raise InputError(f"experiment {d.name}: {len(d.y)} samples, the scenario's gives {n}", file=str(path),
                             key="--data")  # fmt: skip


def identify_scenario(
    scn: Scenario,
    data_path: Path | None = None,
    save_to: Path | None = None,
    progress: bool = False,
    say=None,
) -> Identification:
    """Identify the scenario's plant: run its experiments (or read ``data_path``), fit, judge.

    ``save_to``: write the raw data there (``experiments.npz``) as soon as the experiments are done, before
    the fit. ``say(message)`` is told of each phase; ``progress`` shows the experiments' progress bars.
    """
    t_wall = time.perf_counter()
    say = say or (lambda message: None)
    src = scn.source()
    file = src.get("file") or "<scenario>"
    if scn.plant.model != "scara":
        raise InputError(f"{scn.plant.model}: identification fits the two-axis arm's model (plant.model: scara)",
                         file=file, key="plant.model")  # fmt: skip
    base = Path(src.get("base_dir") or Path.cwd())
    nominal = nominal_params(scn, file)
    cfg = scn.identify
    if data_path is not None:
        data, meta = read_data(scn, Path(data_path))
        sha = meta.get("fmu_sha256", "")
        t_exp = 0.0
    else:
        fmu = resolve_fmu(scn, base, file)
        sha = hashlib.sha256(fmu.read_bytes()).hexdigest()
        data, t0 = [], time.perf_counter()
        for i, exp in enumerate(cfg.experiments):
            say(f"experiment {i + 1}/{len(cfg.experiments)}: {exp.name} ({exp.duration:g} s on the plant)")
            d, _ = run_experiment(scn, exp, base, file, progress=progress)
            data.append(d)
            if d.error:
                break
        if cfg.breakaway is not None and not any(d.error for d in data):
            _, n = phases_for(scn)
            say(f"experiment {len(cfg.experiments) + 1}/{len(cfg.experiments) + 1}: {BREAKAWAY} "
                f"({n * scn.plant.step:.3g} s on the plant: a torque ramp per motor at standstill)")  # fmt: skip
            data.append(run_breakaway(scn, base, file, progress=progress))
        t_exp = time.perf_counter() - t0
        if save_to is not None:
            save_data(save_to, data, {"scenario": scn.name, "fmu_sha256": sha, "plant_step": scn.plant.step})
    failed = next((d for d in data if d.error), None)
    if failed is not None:
        return Identification(scn, data, None, [], "aborted", f"experiment {failed.name}: {failed.error}", sha,
                              t_exp, time.perf_counter() - t_wall)  # fmt: skip
    say(f"fitting {', '.join(cfg.parameters)} to {len(data)} experiments (closed-loop simulations of the model)")
    experiments = experiments_for(scn, data, file)

    def tick(n, cost):
        if n == 1 or n % 5 == 0:
            say(f"fit: simulation {n}, loss {cost:.4g}")

    result = fit(experiments, list(cfg.parameters), nominal, dict(cfg.bounds), cfg.sub_steps, progress=tick)
    poor = poorly_identified(result, cfg.tolerance)
    stiction = None
    ramps = next((d for d in data if d.name == BREAKAWAY), None)
    if ramps is not None:
        say("breakaway: each motor's stiction from its ramps, on the identified model")
        p = nominal.replace(**result.estimate)
        F_c = [result.interval.get(k, (getattr(p, k), getattr(p, k))) for k in ("F_c1", "F_c2")]
        stiction = analyse(scn, ramps, p, experiments[0].x0, cfg.sub_steps, F_c)
        if not _well_bracketed(stiction.stiction_ratio, stiction.ratio_interval, cfg.tolerance):
            poor.append("stiction_ratio")
    status = "poorly identified" if poor else "identified"
    return Identification(
        scn, data, result, poor, status, None, sha, t_exp, time.perf_counter() - t_wall, experiments, stiction
    )  # fmt: skip


def _well_bracketed(estimate: float, interval: tuple[float, float], tolerance: float) -> bool:
    """Whether half the bracket is within ``tolerance`` of the estimate (the ratio's excess over 1 is what
    stiction adds, but the ratio itself is what the model takes, so the test is on the ratio)."""
    lo, hi = interval
    return bool(np.isfinite(estimate) and 0.5 * (hi - lo) <= tolerance * abs(estimate))
