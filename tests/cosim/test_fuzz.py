"""Bad input everywhere, found by a machine: mutated scenario, sweep and tune files and --set / --overlay values.

Every command must end with exit 0, 1 or 2 (3 only for a run that started and was aborted, with its
summary written) and never with a traceback. Bounded and seeded (derandomized), so CI is repeatable.
"""

import copy
import math
import os
from pathlib import Path

import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from cosim.cli import main  # noqa: E402

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
README = Path(__file__).resolve().parents[2] / "README.md"

SCENARIO = yaml.safe_load((SCENARIOS / "lti_switched_12bit.yaml").read_text())
SCENARIO["duration"] = 0.004  # a valid mutant runs for real: keep it cheap

SWEEP = {
    "base": "scenario.yaml",
    "set": {"duration": 0.004},
    "grid": {"sensors.zero_offset_rad": [0.0, 1.0e-4]},
    "montecarlo": {"draws": 1, "seed": 1, "vary": {"plant.parameters.M_L": {"uniform": [0.0, 0.3]}}},
}
TUNE = {
    "base": "scenario.yaml",
    "set": {"duration": 0.004},
    "evaluate": {"grid": {"sensors.zero_offset_rad": [0.0]}},
    "space": {"controller.lti.gain_scale": {"uniform": [0.8, 1.2]}},
    "sampler": "random",
}

NASTY = [
    None,
    -1,
    0,
    1,
    -1.5,
    1e300,
    -1e300,
    math.nan,
    math.inf,
    -math.inf,
    1e7,
    1e12,
    "text",
    "",
    [],
    {},
    [3, 1],
    [1, 1],
    [0, 0],
    True,
    "/",
    "DIR",
    "MISSING",
    "FILE",
    {"uniform": [2, 1]},
    {"int": [5, 1]},
    [1.0e-4],
    {"a": {"b": 1}},
    "..",
    "../escape",
    "x" * 20000,
]


def _paths(doc, prefix=()):
    """Every (path, value) in a nested document."""
    yield prefix, doc
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, prefix + (i,))


def _resolve(value, tmp: Path):
    return (
        {"DIR": str(tmp), "MISSING": str(tmp / "missing.yaml"), "FILE": str(README)}.get(value, value)
        if isinstance(value, str)
        else value
    )


@st.composite
def mutation(draw, doc):
    doc = copy.deepcopy(doc)
    paths = [p for p, _ in _paths(doc) if p]
    path = draw(st.sampled_from(paths))
    op = draw(st.sampled_from(["replace", "replace", "delete", "extra"]))
    value = draw(st.sampled_from(NASTY))
    node = doc
    for part in path[:-1]:
        node = node[part]
    last = path[-1]
    if op == "delete" and isinstance(node, dict):
        del node[last]
    elif op == "extra" and isinstance(node, dict):
        node["unexpected_key"] = value
    else:
        node[last] = value
    return doc, path, op, value


def check(code: int, err: str, out_dir: Path | None = None):
    assert "Traceback" not in err, err
    assert code in (0, 1, 2, 3), (code, err)
    if code == 2:
        assert err.strip() and len(err.strip().splitlines()) == 1, err
    if code == 3 and out_dir is not None:
        written = [p for name in ("summary.json", "sweep.csv", "trials.csv") for p in out_dir.rglob(name)]
        assert written, err


FUZZ = settings(
    max_examples=int(os.environ.get("COSIM_FUZZ_EXAMPLES", "30")),  # deeper: COSIM_FUZZ_EXAMPLES=300
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


def _write(tmp: Path, name: str, doc) -> Path:
    f = tmp / name
    f.write_text(yaml.safe_dump(doc))
    return f


@FUZZ
@given(m=mutation(SCENARIO))
def test_fuzz_scenario_files(tmp_path_factory, capsys, m):
    tmp = tmp_path_factory.mktemp("scn")
    doc = m[0]
    for p, v in list(_paths(doc)):
        if p and isinstance(v, str):
            node = doc
            for part in p[:-1]:
                node = node[part]
            node[p[-1]] = _resolve(v, tmp)
    f = _write(tmp, "scenario.yaml", doc)
    code = main(["run", str(f), "--quiet", "--out", str(tmp / "out")])
    check(code, capsys.readouterr().err, tmp / "out")
    assert {p.name for p in tmp.iterdir()} <= {"scenario.yaml", "out"}  # nothing written beside --out


def _mutant(doc, path, value):
    """One mutant written out by hand: an example a fuzz run once found, kept whatever hypothesis draws."""
    doc = copy.deepcopy(doc)
    node = doc
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return doc, path, "replace", value


def _fuzz_command(tmp_path_factory, capsys, kind: str, doc, *args: str) -> None:
    """A mutated sweep or tune file (beside a valid scenario) through ``cosim KIND``: never a traceback."""
    tmp = tmp_path_factory.mktemp(kind)
    _write(tmp, "scenario.yaml", SCENARIO)
    f = _write(tmp, f"{kind}.yaml", doc)
    code = main([kind, str(f), "--quiet", *args, "--workers", "1", "--out", str(tmp / "out")])
    check(code, capsys.readouterr().err, tmp / "out")
    assert {p.name for p in tmp.iterdir()} <= {"scenario.yaml", f"{kind}.yaml", "out"}


@FUZZ
@given(m=mutation(SWEEP))
@example(m=_mutant(SWEEP, ("grid", "sensors.zero_offset_rad", 0), [3, 1]))  # once a list beside numbers: no table
def test_fuzz_sweep_files(tmp_path_factory, capsys, m):
    _fuzz_command(tmp_path_factory, capsys, "sweep", m[0])


@FUZZ
@given(m=mutation(TUNE))
@example(m=_mutant(TUNE, ("evaluate", "grid"), -1))  # once a TypeError deep in the tune loader
def test_fuzz_tune_files(tmp_path_factory, capsys, m):
    _fuzz_command(tmp_path_factory, capsys, "tune", m[0], "--trials", "1")


KEYS = [
    "duration",
    "plant.step",
    "plant.fmu",
    "sensors.encoder_bits",
    "sensors.zero_offset_rad",
    "controller.rate_hz",
    "controller.lti.kp.0",
    "controller.lti.kp.7",
    "controller.lti.integrator_hz",
    "controller.kind",
    "trajectory.move_s",
    "trajectory.kind",
    "options.watchdog_s",
    "specs",
    "specs.0.window",
    "nokey.deeper",
    "controller.lti",
    "plant.parameters.M_L",
    "plant.parameters.nonsense",
    "duration.sub",
    "",
]
RAW = [
    "-1",
    "0",
    "nan",
    "inf",
    "-inf",
    "1e7",
    "1e300",
    "x",
    "",
    "[]",
    "{}",
    "[3, 1]",
    "null",
    "true",
    "0.004",
    "{a: 1",
    "'",
    "1e-9",
    "builtin:nonexistent",
    "1" * 5000,
    "&a [*a]",
    "..",
    "{a: 1, a: 2}",
]


@FUZZ
@given(key=st.sampled_from(KEYS), raw=st.sampled_from(RAW), as_overlay=st.booleans())
def test_fuzz_set_and_overlay_values(tmp_path_factory, capsys, key, raw, as_overlay):
    tmp = tmp_path_factory.mktemp("set")
    f = _write(tmp, "scenario.yaml", SCENARIO)
    args = ["run", str(f), "--quiet", "--out", str(tmp / "out")]
    if as_overlay:
        ov = tmp / "overlay.yaml"
        ov.write_text(f"{key or 'x'}: {raw or 'null'}\n")
        args += ["--overlay", str(ov)]
    else:
        args += ["--set", f"{key}={raw}"]
    check(main(args), capsys.readouterr().err, tmp / "out")
    assert {p.name for p in tmp.iterdir()} <= {"scenario.yaml", "overlay.yaml", "out"}


@pytest.mark.parametrize("target", ["DIR", "MISSING", "FILE"])
@pytest.mark.parametrize("command", ["run", "sweep", "tune", "report", "check-fmu", "compare"])
def test_paths_that_are_directories_missing_or_not_yaml(tmp_path, capsys, command, target):
    path = _resolve(target, tmp_path)
    args = {
        "compare": ["compare", path, path],
        "run": ["run", path, "--quiet"],
        "tune": ["tune", path, "--quiet"],
        "sweep": ["sweep", path, "--quiet"],
    }.get(command, [command, path])
    code = main(args + (["--out", str(tmp_path / "out")] if command in ("run", "sweep", "tune") else []))
    cap = capsys.readouterr()
    assert code == 2 and "Traceback" not in cap.err + cap.out
    check(code, cap.err)
    if command == "check-fmu" and target == "FILE":  # a file that is no FMU: said in one line
        assert "not an FMU" in cap.err


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("finished")
    f = _write(tmp, "scenario.yaml", SCENARIO)
    assert main(["run", str(f), "--quiet", "--out", str(tmp / "run")]) == 0
    return tmp / "run"


DAMAGE = ["truncate", "garble", "delete", "directory", "empty", "json-list", "json-null"]


@FUZZ
@given(data=st.data())
def test_fuzz_damaged_results_folders(tmp_path_factory, capsys, finished, data):
    """A finished run's folder with one file damaged: ``report``, ``compare`` and ``cosim.load_run`` answer with
    a verdict or one line, never a traceback."""
    import shutil

    import cosim
    from cosim.errors import InputError

    tmp = tmp_path_factory.mktemp("damaged")
    d = tmp / "run"
    shutil.copytree(finished, d)
    files = sorted(p.relative_to(d).as_posix() for p in d.rglob("*") if p.is_file() and p.name != ".cosim.lock")
    f = d / data.draw(st.sampled_from(files))
    how = data.draw(st.sampled_from(DAMAGE))
    raw = f.read_bytes()
    if how == "truncate":
        f.write_bytes(raw[: data.draw(st.integers(0, max(0, len(raw) - 1)))])
    elif how == "garble":
        f.write_bytes(data.draw(st.binary(min_size=1, max_size=200)))
    elif how == "delete":
        f.unlink()
    elif how == "directory":
        f.unlink()
        f.mkdir()
    elif how == "empty":
        f.write_bytes(b"")
    else:
        f.write_text("[1, 2]" if how == "json-list" else "null")
    for args in (["report", str(d)], ["report", str(d), "--format", "html"], ["compare", str(d), str(finished)],
                 ["compare", str(finished), str(d)]):  # fmt: skip
        check(main(args), capsys.readouterr().err)
    try:
        cosim.load_run(d)
    except InputError as exc:
        assert str(d) in str(exc)
