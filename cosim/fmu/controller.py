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


class FmuController:
    """The controller FMU as a controller of :func:`cosim.master.simulate`."""

    def __init__(self, path: Path, scn, file: str) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        emb = check_match(scn, path, file)
        self.path, self.rate_hz = path, scn.controller.rate_hz
        self.q, self.z = scn.sensors.resolution, scn.sensors.zero_offset_rad
        self.dt = scn.plant.step
        md = read_model_description(str(path))
        self.guid = md.guid
        self.scenario = emb.get("name")
        self.unzip = extract(str(path))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzip, modelIdentifier=md.coSimulation.modelIdentifier)
        self.fmu.instantiate()
        self._started = False
        self.tick = 0

    def reset(self) -> None:
        if self._started:
            self.fmu.reset()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self._started = True
        self.tick = 0

    def step(self, j: int, meas: Measurement) -> Command:
        if not self._started:
            self.reset()
        ys = meas.samples_y if meas.samples_y is not None else np.asarray(meas.y)[None, :]
        f = self.fmu
        for y in ys:  # one communication step per latched sample
            counts = [int(np.round((y[0] - self.z) / self.q)), int(np.round((y[1] - self.z) / self.q))]
            f.setInteger(VR_COUNT, counts)
            f.doStep(currentCommunicationPoint=self.tick * self.dt, communicationStepSize=self.dt)
            self.tick += 1
        u = np.array(f.getReal(VR_U))
        served, status = f.getInteger([VR_SERVED, VR_STATUS])
        past_end = f.getBoolean([VR_PAST_END])[0]
        sigma = None if served == 0 else (1 if served == 1 else 0)
        return Command(u=u, sigma=sigma, info={"status": int(status), "past_end": bool(past_end)})

    def close(self) -> None:
        import shutil

        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.unzip, ignore_errors=True)
