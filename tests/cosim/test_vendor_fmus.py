"""FMUs that stand for vendor ones: each runs, or fails, with the message a user needs."""

import json
import re
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cosim.cli import main
from fmu_plant.build import build_fmu

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
VENDOR_MAP = (
    "{u1: Amp.cmd1, u2: Amp.cmd2, theta1: Arm.q1, theta2: Arm.q2, theta_m1: Motor1.phi, "
    "theta_m2: Motor2.phi, dtheta1: Arm.qd1, dtheta2: Arm.qd2, dtheta_m1: Motor1.w, dtheta_m2: Motor2.w}"
)


def rewrite(src: Path, dst: Path, drop=lambda name: False, edit_md=lambda md: md) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if drop(item.filename):
                continue
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = edit_md(data.decode()).encode()
            zout.writestr(item, data)
    return dst


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("vendor")
    base = build_fmu(out=d / "SCARA.fmu")
    me_only = rewrite(
        base,
        d / "me_only.fmu",
        edit_md=lambda md: re.sub(
            r"<CoSimulation(.*?)</CoSimulation>",
            r'<ModelExchange modelIdentifier="SCARA"></ModelExchange>',
            md,
            flags=re.S,
        ),
    )
    no_binary = rewrite(base, d / "no_binary.fmu", drop=lambda n: n.startswith("binaries/"))
    bad_guid = rewrite(base, d / "bad_guid.fmu", edit_md=lambda md: re.sub(r'guid="[^"]+"', 'guid="{0000}"', md))
    return {
        "base": base,
        "vendor2": build_fmu(out=d / "vendor2.fmu", fmi=2, variant="vendor-demo"),
        "vendor3": build_fmu(out=d / "vendor3.fmu", fmi=3, variant="vendor-demo"),
        "me_only": me_only,
        "no_binary": no_binary,
        "bad_guid": bad_guid,
        "missing": build_fmu(out=d / "missing.fmu", variant="missing-export"),
    }


def check(capsys, fmu, *extra):
    code = main(["check-fmu", str(fmu), *extra])
    return code, capsys.readouterr().out


def run(tmp_path, fmu, *sets):
    args = [
        "run",
        str(SCENARIOS / "lti_switched_12bit.yaml"),
        "--out",
        str(tmp_path),
        "--quiet",
        "--set",
        f"plant.fmu={fmu}",
        "--set",
        "duration=0.4",
    ]
    for s in sets:
        args += ["--set", s]
    return main(args)


@pytest.mark.parametrize(
    "name, line",
    [
        ("me_only", r"Co-Simulation interface\s+FAIL\s+Model Exchange only"),
        ("no_binary", r"binary for this platform\s+FAIL\s+no binaries/linux64/SCARA.so; binaries for: none\. It ships"),
        ("bad_guid", r"smoke run\s+FAIL\s+.*instantiation failed.*GUID mismatch"),
        ("missing", r"exported functions\s+FAIL\s+1 missing: fmi2GetStringStatus"),
    ],
)
def test_check_fmu_names_the_problem(fmus, capsys, name, line):
    code, out = check(capsys, fmus[name])
    assert code == 2 and re.search(line, out), out


@pytest.mark.parametrize(
    "name, message",
    [
        ("me_only", "Model Exchange only"),
        ("no_binary", "no binaries/linux64/SCARA.so"),
        ("bad_guid", "GUID mismatch"),
        ("missing", "fmi2GetStringStatus"),
    ],
)
def test_broken_fmus_are_refused_before_the_run(fmus, tmp_path, capsys, name, message):
    assert run(tmp_path, fmus[name]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "summary.json").exists()


def test_unmapped_vendor_fmu_fails_its_check_and_the_mapping_fixes_it(fmus, tmp_path, capsys):
    code, out = check(capsys, fmus["vendor3"])
    assert code == 2 and "no variable 'u1' (map it under plant.variables.u1)" in out
    scn = tmp_path / "s.yaml"
    scn.write_text((SCENARIOS / "vendor_demo_fmi3.yaml").read_text())
    code, out = check(capsys, fmus["vendor3"], "--scenario", str(scn))
    assert code == 0, out
    assert re.search(r"variable theta_m1\s+PASS\s+'Motor1.phi': deg \(known\), x0.0174533 to SI", out)
    assert "all 75 present" in out and "smoke run" in out


@pytest.mark.parametrize("fmu", ["vendor2", "vendor3"])
def test_degree_valued_vendor_fmu_reproduces_the_builtin_plant(fmus, tmp_path, fmu):
    ref, other = tmp_path / "ref", tmp_path / "other"
    assert run(ref, fmus["base"]) in (0, 1)
    assert run(other, fmus[fmu], f"plant.variables={VENDOR_MAP}", f"plant.fmi={3 if fmu == 'vendor3' else 2}") in (0, 1)
    a, b = (pd.read_parquet(d / "timeseries.parquet") for d in (ref, other))
    for col in ("theta1", "theta2", "theta_m1", "theta_m2", "e_abs", "u1", "u2"):
        assert np.abs(a[col] - b[col]).max() < 1e-9, col
    s = json.loads((other / "summary.json").read_text())
    assert s["provenance"]["fmi_version"] == ("3.0" if fmu == "vendor3" else "2.0")


def test_fmi3_builtin_equals_fmi2_for_lti_and_a_short_mpc(tmp_path):
    for scn, dur in (("lti_switched_12bit", "0.6"), ("mpc_fullstate_switched", "0.3")):
        outs = []
        for fmi in (2, 3):
            d = tmp_path / f"{scn}{fmi}"
            assert main(
                [
                    "run",
                    str(SCENARIOS / f"{scn}.yaml"),
                    "--out",
                    str(d),
                    "--quiet",
                    "--set",
                    f"plant.fmi={fmi}",
                    "--set",
                    f"duration={dur}",
                ]
            ) in (0, 1)
            outs.append(pd.read_parquet(d / "timeseries.parquet"))
        pd.testing.assert_frame_equal(outs[0], outs[1], check_exact=True)


def test_unknown_unit_needs_a_declared_scale(fmus, tmp_path, capsys):
    odd = rewrite(fmus["vendor2"], tmp_path / "odd.fmu", edit_md=lambda md: md.replace('unit="deg"', 'unit="grad"', 1))
    code, out = check(capsys, odd, "--no-smoke")
    assert code == 2
    assert run(tmp_path / "r", odd, f"plant.variables={VENDOR_MAP}") == 2
    assert "unknown unit 'grad'" in capsys.readouterr().err
