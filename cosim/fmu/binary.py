"""The binary an FMU ships for this platform, and whether it exports every function of its standard.

Both kinds of FMU that ``cosim check-fmu`` checks (a plant, an exported controller) go through here, so that
FMI 2.0 and 3.0 binaries are found the same way: ``binaries/<fmpy.platform>/`` in FMI 2.0, the platform tuple
(``binaries/x86_64-linux/``) in FMI 3.0.
"""

from __future__ import annotations

import ctypes
import os
import re
import tempfile
import zipfile
from pathlib import Path

__all__ = ["binary_name", "binary_checks", "required_functions"]

_ME_ONLY_FMI2 = {
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
}


def binary_name(fmi_version: str, model_identifier: str) -> str:
    """The archive path of the shared library for this platform, e.g. ``binaries/x86_64-linux/M.so``."""
    from fmpy import platform, platform_tuple, sharedLibraryExtension

    folder = platform if fmi_version.startswith("2") else platform_tuple
    return f"binaries/{folder}/{model_identifier}{sharedLibraryExtension}"


def required_functions(version: str) -> list[str]:
    """Every function a Co-Simulation FMU of this version must export (34 in FMI 2, 75 in FMI 3)."""
    import fmpy

    header = "fmi2Functions.h" if version.startswith("2") else "fmi3Functions.h"
    text = (Path(os.path.dirname(fmpy.__file__)) / "c-code" / header).read_text()
    prefix = "fmi2" if version.startswith("2") else "fmi3"
    names = sorted(set(re.findall(rf"FMI[23]_Export\s+{prefix}\w+TYPE\s+({prefix}\w+)\s*;", text)))
    return [n for n in names if n not in _ME_ONLY_FMI2] if prefix == "fmi2" else names


def _missing_exports(path: Path, lib: str, version: str) -> list[str] | None:
    with tempfile.TemporaryDirectory() as tmp, zipfile.ZipFile(path) as z:
        z.extract(lib, tmp)
        try:
            dll = ctypes.CDLL(str(Path(tmp) / lib), mode=ctypes.RTLD_LOCAL)
        except OSError:
            return None
        return [f for f in required_functions(version) if not hasattr(dll, f)]


def binary_checks(path: Path, names: list[str], md) -> list[tuple[str, str, str]]:
    """``(name, status, detail)`` rows: the binary for this platform, then its exported functions."""
    lib = binary_name(md.fmiVersion, md.coSimulation.modelIdentifier)
    if lib not in names:
        found = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2})
        src = (
            " It ships sources: build its binary with fmpy's build tooling."
            if any(n.startswith("sources/") for n in names)
            else ""
        )
        return [("binary for this platform", "FAIL", f"no {lib}; binaries for: {', '.join(found) or 'none'}.{src}")]
    rows = [("binary for this platform", "PASS", lib)]
    missing = _missing_exports(path, lib, md.fmiVersion)
    if missing is None:
        rows.append(("exported functions", "FAIL", "the binary cannot be loaded here"))
    elif missing:
        rows.append(("exported functions", "FAIL", f"{len(missing)} missing: {', '.join(missing)}"))
    else:
        rows.append(("exported functions", "PASS", f"all {len(required_functions(md.fmiVersion))} present"))
    return rows
