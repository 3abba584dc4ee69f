"""A controller FMU (``cosim export-controller``) stepped by the master beside the plant FMU (``controller.kind:
fmu``).

The master quantises the motor angles once, as for any controller, and feeds the FMU the encoder counts of every
latched sample, one communication step (the plant's) each; the FMU computes at its own rate and the command it
holds after the controller tick's step is applied at once, as the Python controller's is.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from controller.base import Command, Measurement

from ..errors import InputError

__all__ = ["FmuController", "embedded_scenario", "check_match"]

VR_U, VR_COUNT, VR_SERVED, VR_STATUS, VR_PAST_END = (1, 2), (10, 11), 12, 13, 21


def embedded_scenario(path: Path) -> dict:
    """What the controller FMU was exported from (``resources/scenario.json``)."""
    try:
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read("resources/scenario.json"))
    except (OSError, KeyError, zipfile.BadZipFile, ValueError) as exc:
        raise InputError(f"not a controller FMU of cosim export-controller ({exc})", file=str(path)) from None


def match_fields(scn) -> dict:
    """The parts of a scenario an exported controller depends on: they must agree between export and run."""
    r = scn.resolved()
    return {
        "trajectory": r["trajectory"],
        "duration": scn.duration,
        "plant_step": scn.plant.step,
        "rate_hz": scn.controller.rate_hz,
        "encoder_resolution": scn.sensors.resolution,
        "encoder_zero_offset": scn.sensors.zero_offset_rad,
        "sharing": scn.controller.sharing,
    }


def check_match(scn, path: Path, file: str) -> dict:
    """Refuse a run whose scenario differs from the FMU's embedded one where the controller depends on it."""
    emb = embedded_scenario(path)
    want = match_fields(scn)
    for key, value in emb["match"].items():
        have = want.get(key)
        if json.dumps(have, sort_keys=True) != json.dumps(value, sort_keys=True):
            raise InputError(
                f"the controller FMU was exported for {key} = {json.dumps(value)}, this scenario has "
                f"{json.dumps(have)} (export it again from this scenario)",
                file=file,
                key="controller.fmu",
                value=str(path),
            )
    return emb


class _Fmu:
    """fmpy's FMI 2.0 or 3.0 slave behind one set of calls (the controller FMU's few)."""

    def __init__(self, path: Path, md) -> None:
        from fmpy import extract

        self.unzip = extract(str(path))
        self.v3 = md.fmiVersion.startswith("3")
        if self.v3:
            from fmpy.fmi3 import FMU3Slave

            self.f = FMU3Slave(guid=md.guid, unzipDirectory=self.unzip, modelIdentifier=md.coSimulation.modelIdentifier)
        else:
            from fmpy.fmi2 import FMU2Slave

            self.f = FMU2Slave(guid=md.guid, unzipDirectory=self.unzip, modelIdentifier=md.coSimulation.modelIdentifier)
        self.f.instantiate()

    def start(self) -> None:
        if self.v3:
            self.f.enterInitializationMode(startTime=0.0)
        else:
            self.f.setupExperiment(startTime=0.0)
            self.f.enterInitializationMode()
        self.f.exitInitializationMode()

    def set_real(self, vr: int, value: float) -> None:
        (self.f.setFloat64 if self.v3 else self.f.setReal)([vr], [float(value)])

    def set_counts(self, counts) -> None:
        (self.f.setInt32 if self.v3 else self.f.setInteger)(list(VR_COUNT), counts)

    def do_step(self, t: float, h: float) -> None:
        self.f.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def command(self) -> tuple[list, int, int, bool]:
        f = self.f
        u = (f.getFloat64 if self.v3 else f.getReal)(list(VR_U))
        served, status = (f.getInt32 if self.v3 else f.getInteger)([VR_SERVED, VR_STATUS])
        return u, served, status, bool(f.getBoolean([VR_PAST_END])[0])

    def reset(self) -> None:
        self.f.reset()

    def close(self) -> None:
        import shutil

        try:
            self.f.terminate()
            self.f.freeInstance()
        finally:
            shutil.rmtree(self.unzip, ignore_errors=True)


class FmuController:
    """The controller FMU as a controller of :func:`cosim.master.simulate`."""

    def __init__(self, path: Path, scn, file: str) -> None:
        from fmpy import read_model_description

        emb = check_match(scn, path, file)
        self.path, self.rate_hz = path, scn.controller.rate_hz
        self.q, self.z = scn.sensors.resolution, scn.sensors.zero_offset_rad
        self.dt = scn.plant.step
        md = read_model_description(str(path))
        self.guid = md.guid
        self.scenario = emb.get("name")
        tunable = {v.name: v.valueReference for v in md.modelVariables if v.variability == "tunable"}
        self.parameters = {}
        for name, value in scn.controller.parameters.items():
            if name not in tunable:
                raise InputError(f"not a tunable parameter of the FMU (it has: {', '.join(tunable) or 'none'})",
                                 file=file, key=f"controller.parameters.{name}", value=value)  # fmt: skip
            self.parameters[tunable[name]] = value
        self.fmu = _Fmu(path, md)
        self._started = False
        self.tick = 0

    def reset(self) -> None:
        if self._started:
            self.fmu.reset()
        for vr, value in self.parameters.items():
            self.fmu.set_real(vr, value)
        self.fmu.start()
        self._started = True
        self.tick = 0

    def step(self, j: int, meas: Measurement) -> Command:
        if not self._started:
            self.reset()
        ys = meas.samples_y if meas.samples_y is not None else np.asarray(meas.y)[None, :]
        f = self.fmu
        for y in ys:  # one communication step per latched sample
            f.set_counts([int(np.round((y[0] - self.z) / self.q)), int(np.round((y[1] - self.z) / self.q))])
            f.do_step(self.tick * self.dt, self.dt)
            self.tick += 1
        u, served, status, past_end = f.command()
        sigma = None if served == 0 else (1 if served == 1 else 0)
        return Command(u=np.array(u), sigma=sigma, info={"status": int(status), "past_end": past_end})

    def close(self) -> None:
        self.fmu.close()


def controller_checks(path: Path, md, names: list[str], scn=None, validate: bool = True) -> list[tuple[str, str, str]]:
    """``cosim check-fmu`` on a controller FMU: ``(name, status, detail)`` rows."""
    from fmpy import platform

    rows = []
    try:
        emb = embedded_scenario(path)
    except InputError as exc:
        return [("embedded scenario", "FAIL", str(exc))]
    rows.append(("controller FMU", "PASS", f"the {emb.get('kind')} controller of scenario {emb.get('name')}"))
    if validate:
        from fmpy.validation import validate_fmu

        problems = validate_fmu(str(path))
        rows.append(("validation", "FAIL" if problems else "PASS", "; ".join(problems) or "fmpy validates it"))
    sources = [n for n in names if n.startswith("sources/") and n.endswith(".c")]
    rows.append(("sources", "PASS" if sources else "WARN", f"{len(sources)} C files (to build it elsewhere)"))
    binary = f"binaries/{platform}/{md.coSimulation.modelIdentifier}"
    if not any(n.startswith(binary) for n in names):
        rows.append(("binary", "FAIL", f"no {binary} for this platform: build it from sources/"))
        return rows
    rows.append(("binary", "PASS", binary))
    if scn is not None:
        try:
            check_match(scn, path, "<scenario>")
            rows.append(("scenario match", "PASS", "trajectory, duration, rates, encoder and sharing agree"))
        except InputError as exc:
            rows.append(("scenario match", "FAIL", str(exc)))
    rows.append(_smoke(path, md, emb))
    return rows


def _smoke(path: Path, md, emb: dict) -> tuple[str, str, str]:
    """Two controller samples from counts held at 0, a reset, the same again: finite commands, equal twice."""
    match = emb.get("match", {})
    dt = float(match.get("plant_step", 2e-4))
    ratio = max(int(round(1.0 / (float(match.get("rate_hz", 1000.0)) * dt))), 1)
    fmu = None
    try:
        fmu = _Fmu(path, md)
        runs = []
        for _ in range(2):
            fmu.start()
            us = []
            for i in range(2 * ratio + 1):
                fmu.set_counts([0, 0])
                fmu.do_step(i * dt, dt)
                us.append(fmu.command()[0])
            runs.append(np.array(us))
            fmu.reset()
    except Exception as exc:  # noqa: BLE001 - whatever the FMU does wrong is the check's finding
        return ("smoke run", "FAIL", f"{type(exc).__name__}: {exc}")
    finally:
        if fmu is not None:
            fmu.close()
    if not np.all(np.isfinite(runs[0])):
        return ("smoke run", "FAIL", "a command is not finite")
    if not np.array_equal(runs[0], runs[1]):
        return ("smoke run", "FAIL", "after fmi2Reset the same inputs gave other commands")
    return ("smoke run", "PASS", f"{2 * ratio + 1} steps, reset, the same commands again")
