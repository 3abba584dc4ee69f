"""The plant adapter: one FMU behind the plant contract (docs/vendor-fmus.md).

Contract names: inputs ``u1``, ``u2`` [V]; outputs ``theta1``, ``theta2``,
``theta_m1``, ``theta_m2`` [rad] and, for full-state scenarios, the four
rates [rad/s]. ``mapping`` renames contract names to the FMU's own.

The hot path (``set_inputs``, ``do_step``, ``read``) calls the FMU's C
functions directly with value references resolved once and ctypes buffers
allocated once; nothing is allocated per step.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
from pathlib import Path

import numpy as np

from fmu_plant.model import SCARA

from ..errors import InputError, RunAborted

__all__ = ["FmuPlant", "PlantError", "INPUT_NAMES", "OUTPUT_NAMES", "REQUIRED_OUTPUTS"]

# the plant contract of the two-axis SCARA, from its definition (another model's: FmuPlant(model=...))
INPUT_NAMES = SCARA.inputs
OUTPUT_NAMES = SCARA.state_names
REQUIRED_OUTPUTS = SCARA.positions
MEASURED_NAMES = SCARA.measured  # what the encoders read
_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")

# Codes of the last call made into the plant (or the controller), written to ``FmuPlant.trace[0]``
# before each call, so that a supervisor can name the call after a crash.
CALL_NONE, CALL_INSTANTIATE, CALL_SET_START, CALL_INIT, CALL_SET_INPUTS, CALL_DO_STEP, CALL_GET = range(7)
CALL_TERMINATE, CALL_CONTROLLER = 7, 8
_CALLS = {  # code -> (FMI 2.0 name, FMI 3.0 name)
    CALL_INSTANTIATE: ("fmi2Instantiate", "fmi3InstantiateCoSimulation"),
    CALL_SET_START: ("fmi2SetReal (start values)", "fmi3SetFloat64 (start values)"),
    CALL_INIT: ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
    CALL_SET_INPUTS: ("fmi2SetReal", "fmi3SetFloat64"),
    CALL_DO_STEP: ("fmi2DoStep", "fmi3DoStep"),
    CALL_GET: ("fmi2GetReal", "fmi3GetFloat64"),
    CALL_TERMINATE: ("fmi2Terminate", "fmi3Terminate"),
    CALL_CONTROLLER: ("the controller step", "the controller step"),
}


class PlantError(RunAborted):
    """The FMU returned Discard, Error or Fatal, or produced a non-finite value."""


class FmuPlant:
    """An FMI 2.0 or 3.0 Co-Simulation FMU driven through its C API.

    Parameters
    ----------
    path : path-like
        The ``.fmu`` file.
    mapping : dict, optional
        Contract name -> FMU variable name, for FMUs whose names differ.
    full_state : bool
        Require the four rates as well as the four angles.
    instance_name : str
        FMI instance name.
    scale : dict, optional
        Contract name -> factor with ``SI = factor * FMU value``, for units the
        model description does not define; otherwise units are read from it.
    model : PlantModel, optional
        The plant contract: inputs ``u1 .. uK``, the state outputs, the measured motor angles (default: the
        two-axis SCARA's, :data:`fmu_plant.model.SCARA`).
    """

    def __init__(
        self,
        path,
        mapping: dict[str, str] | None = None,
        full_state: bool = False,
        instance_name: str = "plant",
        scale: dict[str, float] | None = None,
        model=None,
    ) -> None:
        from fmpy import extract, read_model_description

        model = model or SCARA
        self.model = model
        inputs, states = model.inputs, model.state_names  # the contract of this model
        self.input_names, self.output_names = inputs, states

        self.path = Path(path)
        if not self.path.is_file():
            what = "a directory, not an FMU file" if self.path.is_dir() else "FMU file not found"
            raise InputError(f"{what}: {self.path}", key="plant.fmu")
        from .archive import check_archive

        try:
            check_archive(self.path)
        except InputError as exc:
            raise InputError(exc.message, file=str(self.path), key="plant.fmu") from None
        try:
            self.md = read_model_description(str(self.path), validate=False)
        except Exception as exc:  # fmpy raises bare Exceptions for bad archives
            raise InputError(f"cannot read the model description of {self.path}: {exc}", key="plant.fmu") from None
        if self.md.coSimulation is None:
            kind = "it is Model Exchange only" if self.md.modelExchange is not None else "no interface at all"
            raise InputError(
                f"{self.path.name} has no Co-Simulation interface ({kind}); cosim steps Co-Simulation FMUs",
                key="plant.fmu",
            )
        if self.md.fmiVersion not in ("2.0", "3.0"):
            raise InputError(
                f"{self.path.name}: FMI {self.md.fmiVersion} is not supported (need 2.0 or 3.0)", key="plant.fmu"
            )
        self.v3 = self.md.fmiVersion == "3.0"
        self.mapping = {name: name for name in inputs + states}
        self.mapping.update(mapping or {})
        self.by_name = {v.name: v for v in self.md.modelVariables}
        need = inputs + (states if full_state else model.positions)
        for contract in need:
            fmu_name = self.mapping[contract]
            if fmu_name not in self.by_name:
                raise InputError(
                    f"the FMU has no variable {fmu_name!r} for contract {contract!r}", key=f"plant.variables.{contract}"
                )
        self.out_names = tuple(c for c in states if self.mapping[c] in self.by_name)
        self.units = {}  # contract name -> (factor to SI, how it was found)
        for contract in inputs + self.out_names:
            self.units[contract] = self._unit(contract, (scale or {}).get(contract))
        self.log_lines: list[str] = []
        self._unzipdir = tempfile.mkdtemp(prefix="scara-plant-")
        extract(str(self.path), self._unzipdir)
        self._instance_name = instance_name
        self._fmu = None
        self.time = 0.0

        vr_in = [self.by_name[self.mapping[c]].valueReference for c in inputs]
        vr_out = [self.by_name[self.mapping[c]].valueReference for c in self.out_names]
        self.K = len(inputs)
        self._vr_in = (ctypes.c_uint * self.K)(*vr_in)
        self._u = (ctypes.c_double * self.K)()
        self._vr_out = (ctypes.c_uint * len(vr_out))(*vr_out)
        self._y = (ctypes.c_double * len(vr_out))()
        self._y_np = np.ctypeslib.as_array(self._y)
        self.outputs = np.zeros(len(states))  # contract order; NaN where absent
        self._out_index = np.array([states.index(c) for c in self.out_names])
        self._f_in = [self.units[c][0] for c in inputs]
        idx = [states.index(c) for c in model.measured]
        contiguous = idx == list(range(idx[0], idx[0] + len(idx)))
        # the motor angles' columns of ``outputs``: a slice where they are adjacent (a view, not a copy)
        self.measured_index = slice(idx[0], idx[-1] + 1) if contiguous else np.array(idx)
        self._f_out = np.array([self.units[c][0] for c in self.out_names])
        self._y_si = np.empty(len(self.out_names))  # scratch: no allocation per step
        # the last call into the FMU (codes in cosim.master); a supervisor may put this in shared memory
        self.trace = np.zeros(1, dtype=np.int64)
        if len(self.out_names) < len(states):
            self.outputs[:] = np.nan

    def _unit(self, contract: str, declared: float | None) -> tuple[float, str]:
        from .units import KIND_OF, UnitProblem, si_factor

        if declared is not None:
            return float(declared), f"plant.scale {declared:g}"
        v = self.by_name[self.mapping[contract]]
        unit = getattr(v, "unit", None) or (getattr(v.declaredType, "unit", None) if v.declaredType else None)
        try:
            return si_factor(unit, KIND_OF[contract], self.md.unitDefinitions)
        except UnitProblem as exc:
            raise InputError(f"{self.mapping[contract]}: {exc}", key=f"plant.scale.{contract}") from None

    # -- life cycle ------------------------------------------------------
    def _logger(self, env, instance, status, category, message) -> None:
        try:
            text = message.decode("utf-8", "replace") if message else ""
            label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
            self.log_lines.append(f"[{label}] {text}")
        except Exception:  # a logger must never raise into C
            pass

    def _logger3(self, env, status, category, message) -> None:
        self._logger(env, None, status, category, message)

    def instantiate(
        self, parameters: dict[str, float] | None = None, start: dict[str, float] | None = None, t0: float = 0.0
    ) -> None:
        """Instantiate, set start values and parameters, initialise.

        ``parameters`` are by the FMU's own names; ``start`` by contract
        names (initial state through the state outputs' start values).
        """
        self.trace[0] = CALL_INSTANTIATE
        if self.v3:
            self._instantiate3(t0)
        else:
            self._instantiate2(t0)
        self.trace[0] = CALL_SET_START
        for name, value in (parameters or {}).items():
            self._set_start(name, value, f"plant.parameters.{name}")
        for contract, value in (start or {}).items():
            if contract.startswith("__param__"):  # a parameter that sets the initial state
                name = contract.removeprefix("__param__")
                self._set_start(name, value, f"plant.initial ({name})")
            else:
                factor = self.units[contract][0] if contract in self.units else 1.0
                self._set_start(self.mapping[contract], value / factor, f"initial state {contract}")
        self.trace[0] = CALL_INIT
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)
        self.time = t0
        self.read()

    def _instantiate2(self, t0: float) -> None:
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        self._callbacks = fmi2CallbackFunctions()
        self._logger_c = fmi2CallbackLoggerTYPE(self._logger)
        self._callbacks.logger = self._logger_c
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        self._calloc = fmi2CallbackAllocateMemoryTYPE(lambda n, s: libc.calloc(n, s))
        self._free = fmi2CallbackFreeMemoryTYPE(lambda p: libc.free(ctypes.c_void_p(p)))
        self._callbacks.allocateMemory = self._calloc
        self._callbacks.freeMemory = self._free
        fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self._instance_name,
        )
        try:
            fmu.instantiate(callbacks=self._callbacks)
        except Exception:
            raise PlantError(
                self._with_log(f"{self.path.name}: instantiation failed (GUID mismatch or a broken binary?)")
            ) from None
        self._fmu = fmu
        self._c = fmu.component
        self._set_real, self._get_real, self._do_step = fmu.dll.fmi2SetReal, fmu.dll.fmi2GetReal, fmu.dll.fmi2DoStep
        self._call("setupExperiment", lambda: fmu.setupExperiment(startTime=t0))
        self._call("enterInitializationMode", fmu.enterInitializationMode)

    def _instantiate3(self, t0: float) -> None:
        from fmpy.fmi3 import FMU3Slave

        fmu = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self._instance_name,
        )
        try:
            fmu.instantiate(logMessage=self._logger3)
        except Exception:
            raise PlantError(
                self._with_log(
                    f"{self.path.name}: instantiation failed (instantiation token mismatch or a broken binary?)"
                )
            ) from None
        self._fmu = fmu
        self._c = fmu.component
        self._set_real, self._get_real, self._do_step = (
            fmu.dll.fmi3SetFloat64,
            fmu.dll.fmi3GetFloat64,
            fmu.dll.fmi3DoStep,
        )
        self._b1, self._b2, self._b3 = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
        self._last = ctypes.c_double()
        self._refs = (ctypes.byref(self._b1), ctypes.byref(self._b2), ctypes.byref(self._b3), ctypes.byref(self._last))
        self._call("enterInitializationMode", lambda: fmu.enterInitializationMode(startTime=t0))

    def _set_start(self, name: str, value, key: str) -> None:
        v = self.by_name.get(name)
        if v is None:
            raise InputError(f"the FMU has no variable {name!r}", key=key)
        vr = [v.valueReference]
        f = self._fmu
        if v.type == "Enumeration" and isinstance(value, str):
            items = {i.name: int(i.value) for i in v.declaredType.items} if v.declaredType else {}
            if value not in items:
                raise InputError(f"value {value!r} is not one of {sorted(items)}", key=key)
            value = items[value]
        if isinstance(value, str):
            raise InputError(f"expected a number for a {v.type} variable, got {value!r}", key=key)
        if v.type in ("Real", "Float64", "Float32"):
            setter = (f.setFloat64 if v.type == "Float64" else f.setFloat32) if self.v3 else f.setReal
            self._call(f"set {name}", lambda: setter(vr, [float(value)]))
        elif v.type in ("Integer", "Enumeration", "Int32", "Int64"):
            if self.v3:
                setter = f.setInt32 if v.type == "Int32" else f.setInt64
            else:
                setter = f.setInteger
            self._call(f"set {name}", lambda: setter(vr, [int(value)]))
        elif v.type == "Boolean":
            self._call(f"set {name}", lambda: f.setBoolean(vr, [bool(value)]))
        else:
            raise InputError(f"variables of type {v.type} cannot be set", key=key)

    def _with_log(self, msg: str) -> str:
        tail = "; ".join(self.log_lines[-3:])
        return f"{msg} (FMU log: {tail})" if tail else msg

    def _call(self, what: str, fn) -> None:
        try:
            fn()
        except Exception as exc:
            raise PlantError(self._with_log(f"{self.path.name}: {what} failed: {exc}")) from None

    def terminate(self) -> None:
        """Terminate and free the instance (safe to call twice)."""
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            self.trace[0] = CALL_TERMINATE
            try:
                fmu.terminate()
            except Exception:
                pass
            try:
                fmu.freeInstance()
            except Exception:
                pass
        shutil.rmtree(self._unzipdir, ignore_errors=True)

    def __enter__(self) -> FmuPlant:
        return self

    def __exit__(self, *exc) -> None:
        self.terminate()

    # -- hot path --------------------------------------------------------
    def set_inputs(self, u) -> None:
        """The commands ``u`` [V], one per motor (``u1 .. uK``)."""
        self.trace[0] = CALL_SET_INPUTS
        K = self.K
        for m in range(K):
            self._u[m] = u[m] / self._f_in[m]
        if self.v3:
            status = self._set_real(self._c, self._vr_in, K, self._u, K)
        else:
            status = self._set_real(self._c, self._vr_in, K, self._u)
        if status > 1:
            shown = ", ".join(f"u{m + 1}={float(u[m])}" for m in range(K))
            raise PlantError(self._with_log(f"setting {shown} returned {_STATUS[min(status, 5)]}"))

    def do_step(self, t: float, h: float) -> None:
        self.trace[0] = CALL_DO_STEP
        if self.v3:
            status = self._do_step(self._c, t, h, True, *self._refs)
        else:
            status = self._do_step(self._c, t, h, 1)
        if status > 1:
            fn = "fmi3DoStep" if self.v3 else "fmi2DoStep"
            raise PlantError(self._with_log(f"{fn} at t = {t:.6g} s returned {_STATUS[min(status, 5)]}"))
        self.time = t + h

    def read(self) -> np.ndarray:
        """Read the outputs into ``self.outputs`` (contract order, SI) and return it."""
        n = len(self._y)
        self.trace[0] = CALL_GET
        if self.v3:
            status = self._get_real(self._c, self._vr_out, n, self._y, n)
        else:
            status = self._get_real(self._c, self._vr_out, n, self._y)
        if status > 1:
            raise PlantError(self._with_log(f"getting the outputs returned {_STATUS[min(status, 5)]}"))
        np.multiply(self._y_np, self._f_out, out=self._y_si)
        self.outputs[self._out_index] = self._y_si
        if not np.isfinite(self._y_si).all():
            raise PlantError(self._with_log(f"non-finite plant output at t = {self.time:.6g} s"))
        return self.outputs

    def call_name(self, code: int) -> str:
        """The FMI function behind a trace code (``CALL_*``)."""
        names = _CALLS.get(code)
        return names[self.v3] if names else "no call yet"

    # -- conveniences (not for the hot path) -------------------------------
    def get(self, names: list[str]) -> list[float]:
        """Values of FMU variables by their own names."""
        vrs = [self.by_name[n].valueReference for n in names]
        return self._fmu.getFloat64(vrs) if self.v3 else self._fmu.getReal(vrs)

    def get_state(self):
        """Opaque FMU state (``fmi2GetFMUstate``)."""
        return self._fmu.getFMUState()

    def set_state(self, state) -> None:
        self._fmu.setFMUState(state)
        self.read()

    def free_state(self, state) -> None:
        self._fmu.freeFMUState(state)
