"""``cosim export-controller``: a scenario's controller as an FMI 2.0 or 3.0 Co-Simulation FMU any master runs.

The FMU holds the controller's C (``controller/csrc``) and its FMI glue in ``sources/``, with the build
description, so a user on another platform can build its binary; the binary for this one, built with the
same arithmetic flags as the Python binding (``-O3 -ffp-contract=off``, no ``-ffast-math``), so both give
the same bits; and in ``resources/controller.bin`` everything precomputed (reference, LTV and MPC data,
filter weights and noise). Its communication step is the plant's: every step latches the encoders, the
controller computes at its own rate and holds the command between.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import tempfile
import uuid
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .errors import InputError
from .scenario import Scenario

__all__ = ["export_controller", "check_exportable", "GLUE"]

_ROOT = Path(__file__).resolve().parents[1]
# the project's generic FMI glue (the plant's too) over the controller's model adaptor
_MODEL = [_ROOT / "fmu_plant" / "common" / "model.h", _ROOT / "controller" / "fmi" / "ctrl_model.c"]
GLUE = {
    2: [_ROOT / "fmu_plant" / "fmi2" / "fmi2Functions.c", *_MODEL],
    3: [
        _ROOT / "fmu_plant" / "fmi3" / "fmi3Functions.c",
        _ROOT / "fmu_plant" / "fmi3" / "fmi3Unsupported.c",
        _ROOT / "fmu_plant" / "fmi3" / "fmi3Glue.h",
        *_MODEL,
    ],
}
HEADERS = {  # the standard's headers the glue includes; shipped in sources/ so that it builds with a compiler alone
    2: ["fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"],
    3: ["fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"],
}
LICENSE_NAME = "LICENSE-FMI-headers.txt"
MODEL_IDENTIFIER = "ScaraController"
# the same arithmetic as the Python binding (controller.clib.FLAGS): the FMU and Python agree bit for bit
C_FLAGS = ["-O3", "-ffp-contract=off", "-Werror", "-fvisibility=hidden"]


def _fmi_headers(fmi: int) -> list[Path]:
    """The FMI headers of version ``fmi`` (fmpy's copies of the standard's)."""
    import fmpy

    return [Path(fmpy.__file__).parent / "c-code" / name for name in HEADERS[fmi]]


def _header_license(fmi: int) -> str:
    """The copyright and the 2-clause BSD licence the header carries, as the text of the licence file that must
    travel with it."""
    lines = _fmi_headers(fmi)[0].read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if "Copyright" in line)
    end = next(i for i, line in enumerate(lines) if "POSSIBILITY OF SUCH DAMAGE" in line)
    body = "\n".join(line.strip() for line in lines[start : end + 1])
    return (
        f"The FMI {fmi}.0 headers in this folder ({', '.join(HEADERS[fmi])}) are the standard's, unchanged, "
        "under this licence:\n\n" + body + "\n"
    )


def _info(scn: Scenario) -> list[tuple[str, float, str]]:
    """The settings fixed at export, as read-only variables: ``(name, value, description)``."""
    c = scn.controller
    rows = [
        ("rate_hz", c.rate_hz, "controller rate [Hz]"),
        ("plant_step", scn.plant.step, "the communication step the FMU expects: the plant's [s]"),
        ("duration", scn.duration, "the precomputed reference's length [s]; past it the final pose is held"),
        *_encoder_rows(scn),
        ("n_patterns", float(scn.topology.n_pat), f"service patterns of the wiring {scn.topology}"),
    ]
    if c.kind == "mpc":
        m = c.mpc
        rows += [("N", m.N, "prediction horizon [samples]"), ("Ns", m.Ns, "switching freedom in the horizon")]
        for name in ("Q", "P", "R", "Q_arm"):
            for i, v in enumerate(getattr(m, name)):
                rows.append((f"{name}{i + 1}", v, f"MPC weight {name}[{i}] (fixed at export)"))
    else:
        t = c.lti
        rows += [(f"kp{i + 1}", v, f"LTI gain of motor {i + 1} [V/rad]") for i, v in enumerate(t.kp)]
        rows.append(("gain_scale", t.gain_scale, "LTI gain scale"))
    return rows


def _encoder_rows(scn: Scenario) -> list[tuple[str, float, str]]:
    """The encoders' resolution and zero offset: one pair for all, or one per motor where they differ."""
    sen, K = scn.sensors, scn.topology.K
    if sen.uniform:
        return [("encoder_resolution", sen.resolution, "encoder code width [rad]"),
                ("encoder_zero_offset", sen.zero_offset, "encoder code offset [rad]")]  # fmt: skip
    rows = [(f"encoder_resolution{m + 1}", q, f"encoder {m + 1} code width [rad]")
            for m, q in enumerate(sen.resolutions(K))]  # fmt: skip
    return rows + [(f"encoder_zero_offset{m + 1}", z, f"encoder {m + 1} code offset [rad]")
                   for m, z in enumerate(sen.zero_offsets(K))]  # fmt: skip


def encoder_arrays(scn: Scenario):
    """``(q, zero_offset)`` as the controller's data file takes them: scalars, or one per motor."""
    sen, K = scn.sensors, scn.topology.K
    return (sen.resolution, sen.zero_offset) if sen.uniform else (sen.resolutions(K), sen.zero_offsets(K))


def check_exportable(scn: Scenario, file: str) -> None:
    c = scn.controller
    if c.kind == "mpc":
        if c.estimator.kind != "ukf":
            raise InputError("a drive has no full state: export an MPC with estimator.kind: ukf", file=file,
                             key="controller.estimator.kind", value=c.estimator.kind)  # fmt: skip
        if c.mpc.backend != "fast":
            raise InputError("only backend fast runs in C", file=file, key="controller.mpc.backend",
                             value=c.mpc.backend)  # fmt: skip
        if c.estimator.ukf.impl != "compiled":
            raise InputError("only impl compiled runs in C", file=file, key="controller.estimator.ukf.impl",
                             value=c.estimator.ukf.impl)  # fmt: skip


def _variables(scn: Scenario) -> list[dict]:
    """The FMU's variables (:mod:`controller.fmi_table`), one table for both FMI versions."""
    from controller.fmi_table import controller_variables

    noise = None
    if scn.controller.kind == "mpc":  # tunable: no new precompute
        u = scn.controller.estimator.ukf
        arm = -1.0 if u.arm_process_std is None else u.arm_process_std
        noise = {"process_std": u.process_std, "arm_process_std": arm, "disturbance_std": u.disturbance_std,
                 "r_scale": u.r_scale}  # fmt: skip
    table = controller_variables(scn.topology.K, noise, [(name, desc) for name, _value, desc in _info(scn)])
    return [
        dict(name=v.name, vr=v.vr, causality=v.causality, variability=v.variability, type=v.type, initial=v.initial,
             start=v.start, unit=v.unit, desc=v.desc)
        for v in table
    ]  # fmt: skip


def _description(scn: Scenario, versions: dict) -> str:
    ver = ", ".join(f"{k} {v}" for k, v in versions.items())
    return (
        f"The controller of scenario {scn.name} ({scn.controller.kind}, {scn.controller.rate_hz:g} Hz, "
        f"{scn.duration:g} s of reference), exported by scara-cosim ({ver})"
    )


def _attrs(v: dict) -> str:
    a = f'name="{v["name"]}" valueReference="{v["vr"]}" causality="{v["causality"]}" variability="{v["variability"]}"'
    if v.get("initial"):
        a += f' initial="{v["initial"]}"'
    return a + f" description={quoteattr(v['desc'])}"


UNITS = """  <UnitDefinitions>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="rad"/>
  </UnitDefinitions>"""


def _model_description_fmi2(scn: Scenario, guid: str, sources: list[str], versions: dict) -> str:
    rows = []
    for v in _variables(scn):
        t = f"<{v['type']}" + (f' unit="{v["unit"]}"' if v.get("unit") else "")
        t += f' start="{v["start"]}"' if v.get("start") is not None else ""
        rows.append(f"    <ScalarVariable {_attrs(v)}>\n      {t}/>\n    </ScalarVariable>")
    vs = _variables(scn)
    index = {v["name"]: k + 1 for k, v in enumerate(vs)}
    outputs = "\n".join(f'      <Unknown index="{index[v["name"]]}"/>' for v in vs if v["causality"] == "output")
    initial = "\n".join(
        f'      <Unknown index="{index[v["name"]]}"/>' for v in vs if v["causality"] == "calculatedParameter"
    )
    files = "\n".join(f'        <File name="{f}"/>' for f in sources)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="{MODEL_IDENTIFIER}"
  guid="{guid}"
  description={quoteattr(_description(scn, versions))}
  generationTool="scara-cosim export-controller"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="{MODEL_IDENTIFIER}"
    canHandleVariableCommunicationStepSize="false"
    canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
{files}
    </SourceFiles>
  </CoSimulation>
{UNITS}
  <DefaultExperiment startTime="0" stopTime="{scn.duration:g}" stepSize="{scn.plant.step:g}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{outputs}
    </Outputs>
    <InitialUnknowns>
{initial}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


_FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def _model_description_fmi3(scn: Scenario, token: str, versions: dict) -> str:
    vs = _variables(scn)
    rows = [
        '    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" '
        'description="simulation time"/>'
    ]
    for v in vs:
        a = _attrs(v) + (f' unit="{v["unit"]}"' if v.get("unit") else "")
        a += f' start="{v["start"]}"' if v.get("start") is not None else ""
        rows.append(f"    <{_FMI3_TYPE[v['type']]} {a}/>")
    outputs = "\n".join(f'    <Output valueReference="{v["vr"]}"/>' for v in vs if v["causality"] == "output")
    initial = "\n".join(
        f'    <InitialUnknown valueReference="{v["vr"]}"/>' for v in vs if v["causality"] == "calculatedParameter"
    )
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="{MODEL_IDENTIFIER}"
  instantiationToken="{token}"
  description={quoteattr(_description(scn, versions))}
  generationTool="scara-cosim export-controller"
  variableNamingConvention="flat">
  <CoSimulation
    modelIdentifier="{MODEL_IDENTIFIER}"
    canHandleVariableCommunicationStepSize="false"
    providesIntermediateUpdate="false"
    canReturnEarlyAfterIntermediateUpdate="false"
    hasEventMode="false"/>
{UNITS}
  <DefaultExperiment startTime="0" stopTime="{scn.duration:g}" stepSize="{scn.plant.step:g}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
{outputs}
{initial}
  </ModelStructure>
</fmiModelDescription>
"""


def _build_description_fmi3(sources: list[str]) -> str:
    files = "\n".join(f'      <SourceFile name="{f}"/>' for f in sources)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{MODEL_IDENTIFIER}">
    <SourceFileSet language="C99">
{files}
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
"""


def export_controller(scn: Scenario, out: Path, fmi: int = 2, quiet: bool = True) -> Path:
    """Build the FMU of ``scn``'s controller at ``out`` (see the module docstring). Returns ``out``."""
    from controller.export_data import write_data
    from fmu_plant.build import BuildError, _check_tools, zip_fmu
    from fmu_plant.compile import compile_binary

    from .runner import controller_for
    from .versions import versions

    file = scn.source().get("file") or "<scenario>"
    if fmi not in GLUE:
        raise InputError("expected 2 or 3", file=file, key="--fmi", value=fmi)
    check_exportable(scn, file)
    ctrl = controller_for(scn)
    info = _info(scn)
    from controller.clib import sources as library_sources

    srcs = library_sources() + GLUE[fmi]
    h = hashlib.sha256()
    for p in srcs:
        h.update(p.name.encode() + p.read_bytes())
    with tempfile.TemporaryDirectory(prefix="scara-ctrl-fmu-") as tmp:
        root = Path(tmp) / "fmu"
        (root / "sources").mkdir(parents=True)
        (root / "resources").mkdir()
        data = write_data(
            root / "resources" / "controller.bin", ctrl, scn.ratio, scn.plant.step, *encoder_arrays(scn),
            [v for _, v, _ in info],
        )  # fmt: skip
        h.update(data.read_bytes())
        from .fmu.controller import match_fields

        (root / "resources" / "scenario.json").write_text(
            json.dumps({"name": scn.name, "kind": scn.controller.kind, "match": match_fields(scn)}, indent=1)
        )
        guid = "{" + str(uuid.UUID(bytes=h.digest()[:16])) + "}"
        headers = _fmi_headers(fmi)
        for p in srcs + headers:
            shutil.copyfile(p, root / "sources" / p.name)
        from controller.fmi_table import c_header

        (root / "sources" / "ctrl_vars.h").write_text(c_header(scn.topology.K))
        from fmu_plant.codegen import build_header

        (root / "sources" / "fmu_build.h").write_text(build_header())
        (root / "sources" / LICENSE_NAME).write_text(_header_license(fmi))
        c_files = [p.name for p in srcs if p.suffix == ".c"]
        if fmi == 2:
            md = _model_description_fmi2(scn, guid, c_files, versions())
        else:
            md = _model_description_fmi3(scn, guid, versions())
            (root / "sources" / "buildDescription.xml").write_text(_build_description_fmi3(c_files))
        (root / "modelDescription.xml").write_text(md)
        _check_tools()
        log = Path(tmp) / "build.log"
        try:
            with open(log, "w") as fh:
                compile_binary(root, C_FLAGS, fh if quiet else sys.stdout)
        except Exception as exc:  # noqa: BLE001 - the compiler reports in the log
            detail = log.read_text()[-2000:] if log.exists() else ""
            raise BuildError(f"building the controller FMU failed ({exc}):\n{detail}") from None
        part = zip_fmu(root, Path(tmp) / "out.fmu")
        from fmpy.validation import validate_fmu

        problems = validate_fmu(str(part))
        if problems:
            raise BuildError("the controller FMU does not validate:\n  " + "\n  ".join(problems))
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(part, out.with_suffix(".part"))
        out.with_suffix(".part").replace(out)
    return out
