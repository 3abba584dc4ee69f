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
from controller.fmi_table import VR

from ..errors import InputError

__all__ = ["FmuController", "embedded_scenario", "check_match"]


def embedded_scenario(path: Path) -> dict:
    """What the controller FMU was exported from (``resources/scenario.json``)."""
    from .archive import check_archive

    check_archive(path)
    try:
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read("resources/scenario.json"))
    except (OSError, KeyError, zipfile.BadZipFile, ValueError) as exc:
        raise InputError(f"not a controller FMU of cosim export-controller ({exc})", file=str(path)) from None


def match_fields(scn) -> dict:
    """The parts of a scenario an exported controller depends on: they must agree between export and run."""
    r, K = scn.resolved(), scn.topology.K
    return {
        "trajectory": r["trajectory"],
        "duration": scn.duration,
        "plant_step": scn.plant.step,
        "rate_hz": scn.controller.rate_hz,
        # one value for all encoders, or one per motor (the four-axis machine's differ)
        "encoder_resolution": scn.sensors.resolution if scn.sensors.uniform else scn.sensors.resolutions(K),
        "encoder_zero_offset": scn.sensors.zero_offset if scn.sensors.uniform else scn.sensors.zero_offsets(K),
        "amplifiers": scn.controller.amplifiers,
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
    """fmpy's FMI 2.0 or 3.0 slave behind one set of calls (the controller FMU's few).

    ``log(status, message)``, if given, receives the FMU's log messages (fmpy prints them otherwise); ``unzip``,
    a folder the FMU is already extracted to (it is removed on close)."""

    def __init__(self, path: Path, md, log=None, unzip: str | None = None) -> None:
        from fmpy import extract

        self.unzip = unzip or extract(str(path))
        self.v3 = md.fmiVersion.startswith("3")
        ident = md.coSimulation.modelIdentifier
        names = {v.name for v in md.modelVariables}
        self.K = K = sum(1 for m in range(1, 17) if f"u{m}" in names)  # the motors (controller.fmi_table)
        self.vr_u = [VR["u"] + m for m in range(K)]
        self.vr_count = [VR["count"] + m for m in range(K)]
        if self.v3:
            from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback

            self.f = FMU3Slave(guid=md.guid, unzipDirectory=self.unzip, modelIdentifier=ident)
            if log is None:
                self.f.instantiate()
            else:
                self._log = fmi3LogMessageCallback(lambda _env, st, _cat, msg: log(int(st), msg.decode()))
                self.f.instantiate(logMessage=self._log)
        else:
            from fmpy.fmi2 import FMU2Slave

            self.f = FMU2Slave(guid=md.guid, unzipDirectory=self.unzip, modelIdentifier=ident)
            self.f.instantiate(callbacks=None if log is None else self._callbacks2(log))

    def _callbacks2(self, log):
        from ctypes import byref

        from fmpy.fmi2 import (
            defaultCallbacks,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda _env, _name, st, _cat, msg: log(int(st), msg.decode()))
        cb.allocateMemory = defaultCallbacks.allocateMemory
        cb.freeMemory = defaultCallbacks.freeMemory
        addLoggerProxy(byref(cb))  # fmpy formats the variadic message in C before our logger sees it
        self._cb = cb  # the FMU keeps a pointer to it
        return cb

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
        (self.f.setInt32 if self.v3 else self.f.setInteger)(self.vr_count, counts)

    def do_step(self, t: float, h: float) -> None:
        self.f.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def command(self) -> tuple[list, int, int, bool]:
        f = self.f
        u = (f.getFloat64 if self.v3 else f.getReal)(self.vr_u)
        pattern, status = (f.getInt32 if self.v3 else f.getInteger)([VR["pattern"], VR["status"]])
        return u, pattern, status, bool(f.getBoolean([VR["past_end"]])[0])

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
        K = scn.topology.K
        self.q, self.z = np.array(scn.sensors.resolutions(K)), np.array(scn.sensors.zero_offsets(K))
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
            f.set_counts([int(c) for c in np.round((np.asarray(y) - self.z) / self.q)])
            f.do_step(self.tick * self.dt, self.dt)
            self.tick += 1
        u, pattern, status, past_end = f.command()
        return Command(u=np.array(u), pattern=int(pattern), info={"status": int(status), "past_end": past_end})

    def close(self) -> None:
        self.fmu.close()


def controller_checks(path: Path, md, names: list[str], scn=None, validate: bool = True) -> list[tuple[str, str, str]]:
    """``cosim check-fmu`` on a controller FMU: ``(name, status, detail)`` rows, as for a plant FMU (binary by
    platform, exported functions, validation, a smoke run in a process of its own) and the step contract."""
    from .binary import binary_checks

    rows = []
    try:
        emb = embedded_scenario(path)
    except InputError as exc:
        return [("embedded scenario", "FAIL", str(exc))]
    rows.append(("controller FMU", "PASS", f"the {emb.get('kind')} controller of scenario {emb.get('name')}, "
                                           f"FMI {md.fmiVersion}"))  # fmt: skip
    if validate:
        from fmpy.validation import validate_fmu

        problems = validate_fmu(str(path))
        rows.append(("validation", "FAIL" if problems else "PASS", "; ".join(problems) or "fmpy validates it"))
    sources = [n for n in names if n.startswith("sources/") and n.endswith(".c")]
    headers = [n for n in names if n.startswith("sources/") and n.endswith(".h")]
    rows.append(("sources", "PASS" if sources else "WARN",
                 f"{len(sources)} C files and {len(headers)} headers (to build it elsewhere)"))  # fmt: skip
    rows += binary_checks(path, names, md)
    if scn is not None:
        try:
            check_match(scn, path, "<scenario>")
            rows.append(("scenario match", "PASS", "trajectory, duration, rates, encoder and amplifiers agree"))
        except InputError as exc:
            rows.append(("scenario match", "FAIL", str(exc)))
    failed = [r[0] for r in rows if r[1] == "FAIL"]
    if failed:
        return rows + [("smoke run", "SKIP", f"not run: {', '.join(failed)} failed")]
    return rows + _smoke(path, md, emb)


def _smoke(path: Path, md, emb: dict) -> list[tuple[str, str, str]]:
    """Two controller samples from counts held at 0, a reset, the same again: finite commands, equal twice. In the
    first pass a step of twice the size and one from a wrong time are offered: both must be refused, and the
    commands after them must be those of the second pass, which was offered none. In a process of its own, so
    that a crash of the binary is a FAIL line."""
    from .supervise import call_isolated

    match = emb.get("match", {})
    dt = float(match.get("plant_step", 2e-4))
    ratio = max(int(round(1.0 / (float(match.get("rate_hz", 1000.0)) * dt))), 1)
    n = 2 * ratio + 1

    def smoke(_trace):
        fmu = _Fmu(path, md, log=lambda _status, _msg: None)  # the refusals are wanted: not printed
        try:
            runs, refused = [], []
            for k in range(2):
                fmu.start()
                us = []
                for i in range(n):
                    fmu.set_counts([0] * fmu.K)
                    if k == 0 and i == 1:
                        for t, h in ((i * dt, 2 * dt), ((i + 1) * dt, dt)):
                            try:
                                fmu.do_step(t, h)
                                refused.append(False)
                            except Exception:  # noqa: BLE001 - fmpy raises on the Error status wanted here
                                refused.append(True)
                    fmu.do_step(i * dt, dt)
                    us.append(fmu.command()[0])
                runs.append(np.array(us))
                fmu.reset()
            return runs, refused
        finally:
            fmu.close()

    result = call_isolated(smoke)
    if result[0] != "ok":
        return [("smoke run", "FAIL", f"{result[0]}: {result[1]}")]
    runs, refused = result[1]
    if not np.all(np.isfinite(runs[0])):
        return [("smoke run", "FAIL", "a command is not finite")]
    rows = []
    if not all(refused):
        rows.append(("step contract", "FAIL", "a DoStep of another size or from another time was accepted: a master "
                                              "stepping it at another rate runs it wrong"))  # fmt: skip
    elif not np.array_equal(runs[0], runs[1]):
        rows.append(("step contract", "FAIL", "a refused DoStep changed the commands that followed it"))
    else:
        rows.append(("step contract", "PASS", f"steps of {dt:g} s from its own time only; a refused step changes "
                                              "nothing"))  # fmt: skip
    if not np.array_equal(runs[0], runs[1]):
        rows.append(("smoke run", "FAIL", "after a reset the same inputs gave other commands"))
    else:
        rows.append(("smoke run", "PASS", f"{n} steps, reset, the same commands again"))
    return rows
