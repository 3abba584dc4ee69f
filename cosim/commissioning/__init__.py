"""Commissioning: identify the plant's parameters from what a drive sees, then control with them.

:func:`identify_scenario` runs the scenario's ``identify:`` experiments on its plant FMU and fits the
controller's process model to them (:mod:`.fit`); :mod:`.report` writes the outputs. :func:`commissioned`
is the studies' step (``controller.model.identify: true``): the scenario with the identified parameters,
cached by the plant's FMU, parameters, encoders and the identification's settings.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

import numpy as np

from ..scenario import Scenario
from .run import Identification, identify_scenario

__all__ = ["Identification", "identify_scenario", "commissioned"]


@functools.lru_cache(maxsize=1)
def _code_version() -> str:
    """A hash of every module of ``cosim``: the experiments run through the runner and the master, and take
    the scenario's defaults, so any of them can change what is identified (the controller's own code is in the
    precompute cache's key already). Hashing only this folder kept identifications made by an older master."""
    return _tree_hash(Path(__file__).resolve().parents[1])


def _tree_hash(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def commissioned(scn: Scenario, say=None) -> Scenario:
    """``scn`` with ``controller.model.parameters`` updated from identifying its own plant, when
    ``controller.model.identify`` is set; from ``plant.parameters`` with ``controller.model.from_plant``
    (else ``scn`` itself).

    The identification is cached (the precompute cache): a sweep that draws the same plant twice, or a
    second run, identifies once. A poorly identified parameter is still used, and said; an aborted
    identification raises :class:`~cosim.errors.RunAborted`.
    """
    from ..errors import RunAborted
    from ..precompute import cached_arrays
    from ..runner import resolve_fmu

    if scn.controller.model.from_plant:
        return _told(scn, scn.plant.parameters)
    if not scn.controller.model.identify:
        return scn
    src = scn.source()
    base = Path(src.get("base_dir") or Path.cwd())
    fmu = resolve_fmu(scn, base, src.get("file") or "<scenario>")
    parts = {
        "fmu": hashlib.sha256(fmu.read_bytes()).hexdigest(),
        "plant": scn.plant.model_dump(mode="json"),
        "sensors": scn.sensors.model_dump(mode="json"),
        "identify": scn.identify.model_dump(mode="json"),
        "start": scn.controller.model.parameters,
        "amplifiers": scn.controller.amplifiers,
        "trajectory_start": scn.trajectory.model_dump(mode="json"),
        "code": _code_version(),
    }

    def build():
        ident = identify_scenario(scn, say=say)
        if ident.result is None:
            raise RunAborted(f"identification of the plant failed: {ident.error}")
        names = list(ident.parameters)
        return {
            "values": np.array([ident.parameters[n] for n in names]),
            "names": np.frombuffer(json.dumps(names).encode(), dtype=np.uint8),
            "poor": np.frombuffer(json.dumps(ident.poor).encode(), dtype=np.uint8),
        }

    arrays = cached_arrays("identify", parts, build)
    names = json.loads(bytes(arrays["names"]).decode())
    poor = json.loads(bytes(arrays["poor"]).decode())
    if poor and say is not None:
        say(f"poorly identified, used all the same: {', '.join(poor)}")
    out = _told(scn, dict(zip(names, map(float, arrays["values"]), strict=True)))
    out._source = {
        **scn.source(),
        "identified": {"parameters": out.controller.model.parameters, "poorly_identified": poor},
    }
    return out


def _told(scn: Scenario, values: dict) -> Scenario:
    """A copy of ``scn`` whose controller's model has ``values`` over its own ``controller.model.parameters``.

    The copy is told, not asked to identify again: its resolved form (a run's ``scenario.resolved.yaml``)
    then reruns that very model. With ``identify`` still set, a rerun identified the plant anew from the
    identified values as its start, and found a model a few parts in 1e5 away, which a 12-bit loop can turn
    into another window error. What was identified stays in the run's summary (``source.identified``).
    """
    out = scn.model_copy(deep=True)
    out.controller.model.parameters = {**scn.controller.model.parameters, **values}
    out.controller.model.identify = False
    out.controller.model.from_plant = False
    return out
