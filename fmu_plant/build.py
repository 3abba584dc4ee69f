"""Build the SCARA plant into an FMU: its sources, its model description, its binary compiled from them.

The C sources and the generated files are hashed; the FMU is cached under
that hash, so the built-in FMU is rebuilt only when something that goes into
it changes. Warnings are errors (``-Wall -Wextra -Wpedantic -Werror``) and
only the FMI functions are exported (``-fvisibility=hidden``).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path

from . import codegen
from .compile import compile_binary, compiler
from .variables import VARIANT_DEFINES, variables

__all__ = ["BuildError", "build_fmu", "builtin_fmu", "cache_dir"]

HERE = Path(__file__).resolve().parent
_M = HERE / "model"
COMMON_SOURCES = {  # the generic plant instance behind the model interface
    "instance.c": HERE / "common" / "instance.c",
    "instance.h": HERE / "common" / "instance.h",
    "model.h": HERE / "common" / "model.h",
}
MODEL_SOURCES = {  # per plant model: its equations and its adaptor to the instance (as plant.h)
    "scara": {
        "scara.c": _M / "scara.c", "scara.h": _M / "scara.h", "scara_dyn.c": _M / "scara_dyn.c",
        "scara_dyn.h": _M / "scara_dyn.h", "plant.h": _M / "scara_plant.h", "amplifier.h": _M / "amplifier.h",
    },
    "scara4": {
        "scara4.c": _M / "scara4.c", "scara4.h": _M / "scara4.h", "scara4_dyn.c": _M / "scara4_dyn.c",
        "scara4_dyn.h": _M / "scara4_dyn.h", "plant.h": _M / "scara4_plant.h", "amplifier.h": _M / "amplifier.h",
    },
}  # fmt: skip
# the generic FMI glue, one per version, for every model of the project (the exported controller's too)
GLUE = {
    2: {"fmi2Functions.c": HERE / "fmi2" / "fmi2Functions.c"},
    3: {
        "fmi3Functions.c": HERE / "fmi3" / "fmi3Functions.c",
        "fmi3Unsupported.c": HERE / "fmi3" / "fmi3Unsupported.c",
        "fmi3Glue.h": HERE / "fmi3" / "fmi3Glue.h",
    },
}
C_FLAGS = "-Werror -fvisibility=hidden"  # libm is linked explicitly: the importer may not have it loaded


class BuildError(RuntimeError):
    """The FMU could not be built; the message says what to install or fix."""


def cache_dir() -> Path:
    """Where built FMUs are kept (``$SCARA_COSIM_CACHE`` or ``~/.cache/scara-cosim``)."""
    root = os.environ.get("SCARA_COSIM_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "scara-cosim")
    return Path(root) / "fmu"


def _sources(fmi: int, variant: str, model: str = "scara") -> dict[str, bytes]:
    """Every file of the source FMU except modelDescription (which carries the GUID)."""
    if fmi not in GLUE:
        raise BuildError(f"--fmi: expected 2 or 3, got {fmi!r}")
    if model not in MODEL_SOURCES:
        raise BuildError(f"--model: expected one of {', '.join(MODEL_SOURCES)}, got {model!r}")
    files = {name: path.read_bytes() for name, path in {**COMMON_SOURCES, **MODEL_SOURCES[model]}.items()}
    for glue_name, glue_path in GLUE[fmi].items():
        files[glue_name] = glue_path.read_bytes()
    vs = variables(variant, model)
    # The GUID is a hash of everything but itself: rebuilding identical
    # sources gives an identical FMU, and any change gives a new GUID.
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + files[name] + b"\0")
    h.update(
        repr(
            (
                fmi,
                variant,
                model,
                vs,
                codegen.model_description_fmi2.__code__.co_code,
                codegen.model_description_fmi3.__code__.co_code,
            )
        ).encode()
    )
    for tool in ("codegen.py", "variables.py", "build.py", "compile.py"):
        h.update((HERE / tool).read_bytes())
    guid = "{" + str(uuid.UUID(bytes=h.digest()[:16])) + "}"
    name = codegen.IDENTITY[model][0]
    files["plant_vars.h"] = codegen.c_header(vs, guid, VARIANT_DEFINES.get(variant), name).encode()
    files["fmu_build.h"] = codegen.build_header(VARIANT_DEFINES.get(variant)).encode()
    files["__guid__"] = guid.encode()
    return files


def _check_tools() -> None:
    if compiler() is None:
        raise BuildError("no C compiler found: install one (apt-get install gcc), or name it in $CC")


def build_fmu(
    out: str | os.PathLike | None = None,
    fmi: int = 2,
    variant: str = "builtin",
    force: bool = False,
    quiet: bool = True,
    model: str = "scara",
    notify=None,
) -> Path:
    """Build (or fetch from the cache) a plant FMU.

    Parameters
    ----------
    out : path, optional
        Copy the FMU here. Without it the cached file's path is returned.
    fmi : {2, 3}
        FMI version.
    variant : str
        ``builtin`` or ``vendor-demo`` (other names, angles in degrees).
    force : bool
        Rebuild even if the cache holds this FMU.
    quiet : bool
        Hide the compiler's output unless the build fails.
    model : {"scara", "scara4"}
        The plant: the two-axis arm, or the four-axis machine with the lift and the wrist.
    notify : callable, optional
        ``notify(message)`` is told before a build starts (not when the cache has the FMU).

    Returns
    -------
    pathlib.Path
        The FMU file.
    """
    files = _sources(fmi, variant, model)
    guid = files.pop("__guid__").decode()
    key = guid.strip("{}")
    cached = cache_dir() / f"{codegen.IDENTITY[model][0]}-fmi{fmi}-{variant}-{key}.fmu"
    if force or not cached.exists():
        if notify is not None:
            notify(f"building the plant FMU ({model}, FMI {fmi}.0, {variant}; once per source version: a few "
                   "seconds)")  # fmt: skip
        _build_into(cached, files, guid, fmi, variant, quiet, model)
    if out is None:
        return cached
    out = Path(out)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(cached, out)
    return out


def _build_into(
    target: Path, files: dict[str, bytes], guid: str, fmi: int, variant: str, quiet: bool, model: str = "scara"
) -> None:
    _check_tools()
    from fmpy.validation import validate_fmu

    vs = variables(variant, model)
    with tempfile.TemporaryDirectory(prefix="scara-fmu-") as tmp:
        root = Path(tmp).resolve() / "fmu"
        (root / "sources").mkdir(parents=True)
        for name, data in files.items():
            (root / "sources" / name).write_bytes(data)
        if fmi == 2:
            md = codegen.model_description_fmi2(vs, guid, model)
        else:
            md = codegen.model_description_fmi3(vs, guid, model)
            (root / "sources" / "buildDescription.xml").write_text(codegen.build_description_fmi3(model))
        (root / "modelDescription.xml").write_text(md)
        log = Path(tmp) / "build.log"
        try:
            with open(log, "w") as fh:
                compile_binary(root, C_FLAGS.split(), fh if quiet else sys.stdout)
        except (subprocess.CalledProcessError, OSError) as exc:
            detail = log.read_text()[-3000:] if log.exists() else ""
            raise BuildError(f"building the FMU failed ({exc}):\n{detail}") from None
        fmu_tmp = zip_fmu(root, Path(tmp) / f"{codegen.IDENTITY[model][0]}.fmu")
        problems = validate_fmu(str(fmu_tmp))
        if problems:
            raise BuildError("the built FMU does not validate:\n  " + "\n  ".join(problems))
        target.parent.mkdir(parents=True, exist_ok=True)
        part = target.with_suffix(".part")
        shutil.copyfile(fmu_tmp, part)
        os.replace(part, target)  # atomic: parallel sweeps never see half a file


def zip_fmu(root: Path, dest: Path) -> Path:
    """Pack the FMU folder ``root`` into ``dest``, with fixed timestamps: same sources, same archive bytes."""
    with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as z:
        for path in sorted(root.rglob("*")):
            if path.is_file():
                info = zipfile.ZipInfo(path.relative_to(root).as_posix(), date_time=(2020, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                z.writestr(info, path.read_bytes())
    return dest


def builtin_fmu(fmi: int = 2, model: str = "scara") -> Path:
    """Path of a built-in plant FMU, built on demand."""
    return build_fmu(fmi=fmi, model=model)


if __name__ == "__main__":  # pragma: no cover
    print(build_fmu())
