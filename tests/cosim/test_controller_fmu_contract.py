"""The exported controller FMU keeps its FMI contract in any master: a step of another size or from another time is
refused with Error and a logged reason, and changes nothing; ``cosim check-fmu`` passes it in both FMI versions;
its ``sources/`` build with a C compiler alone."""

import os
import re
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim.api import export_controller
from cosim.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "mpc_ukf_switched_12bit.yaml"
DT = 2e-4
STEPS = 40  # eight controller samples at 1 kHz


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("contract")
    return {v: export_controller(SCENARIO, d / f"ctrl{v}.fmu", fmi=v, set={"duration": 0.05}) for v in (2, 3)}


class Slave:
    """fmpy's low-level slave of either version, its log messages kept."""

    def __init__(self, path: Path, binary: Path | None = None):
        from fmpy import extract, read_model_description

        from cosim.fmu.binary import binary_name

        md = read_model_description(str(path))
        self.unzip = extract(str(path))
        if binary is not None:  # another build of the same sources in place of the shipped binary
            shutil.copyfile(binary, Path(self.unzip) / binary_name(md.fmiVersion, "ScaraController"))
        from cosim.fmu.controller import _Fmu

        self.log: list[tuple[int, str]] = []
        self.fmu = _Fmu(path, md, log=lambda status, msg: self.log.append((status, msg)), unzip=self.unzip)
        self.fmu.start()

    def counts(self, i: int) -> list[int]:
        return [(7 * i) % 5 - 2, -((3 * i) % 4)]  # a few codes of motion, the same in every run

    def run(self, wrong_at: int | None = None, wrong=()) -> np.ndarray:
        """STEPS steps; before the step ``wrong_at`` the (t, h) pairs of ``wrong``, each must raise Error."""
        from fmpy.fmi1 import FMICallException

        rows = []
        for i in range(STEPS):
            self.fmu.set_counts(self.counts(i))
            if i == wrong_at:
                for t, h in wrong:
                    with pytest.raises(FMICallException) as exc:
                        self.fmu.do_step(t, h)
                    assert exc.value.status == 3  # Error, in both versions
            self.fmu.do_step(i * DT, DT)
            u, pattern, status, past_end = self.fmu.command()
            rows.append([*u, pattern, status, past_end])
        return np.array(rows, dtype=float)

    def close(self):
        self.fmu.close()


@pytest.mark.parametrize("version", [2, 3])
def test_a_wrong_step_is_refused_logged_and_changes_nothing(fmus, version):
    """At start-up (step 0), on a controller tick (step 10) and between ticks (step 13): a step of 1 ms (what a master
    at the controller's rate would send), half a step, a communication point one step ahead, one step behind and
    one off by 1 % of a step. Each returns Error with a message naming the expected and the received values; the
    run then goes on exactly as one that was never offered them."""
    clean = Slave(fmus[version])
    reference = clean.run()
    clean.close()
    assert np.any(reference[:, :2] != 0.0)
    for at in (0, 10, 13):
        t = at * DT
        wrong = [(t, 1e-3), (t, DT / 2), (t + DT, DT), (t - DT, DT), (t + 0.01 * DT, DT)]
        s = Slave(fmus[version])
        got = s.run(wrong_at=at, wrong=wrong)
        s.close()
        assert np.array_equal(got, reference), at
        errors = [m for st, m in s.log if st == 3]
        assert len(errors) == len(wrong), s.log
        assert "communication step 0.001 s refused" in errors[0] and "steps of 0.0002 s" in errors[0]
        assert "communication step 0.0001 s refused" in errors[1]
        for msg, t_sent in zip(errors[2:], (t + DT, t - DT, t + 0.01 * DT), strict=True):
            m = re.match(r"communication point (\S+) s refused: the controller is at (\S+) s \((\d+) x 0.0002 s\)",
                         msg)  # fmt: skip
            assert m, msg
            assert (float(m[1]), float(m[2]), int(m[3])) == (t_sent, t, at), msg


@pytest.mark.parametrize("version", [2, 3])
def test_the_round_off_of_a_master_that_adds_its_steps_is_accepted(fmus, version):
    """A master that accumulates t += h rather than counting ticks sends points a few ulps off: accepted, same run."""
    from cosim.fmu.controller import _Fmu

    s = Slave(fmus[version])
    reference = s.run()
    s.close()
    s = Slave(fmus[version])
    t, rows = 0.0, []
    for i in range(STEPS):
        s.fmu.set_counts(s.counts(i))
        _Fmu.do_step(s.fmu, t, DT)
        t += DT
        u, pattern, status, past_end = s.fmu.command()
        rows.append([*u, pattern, status, past_end])
    s.close()
    assert t != STEPS * DT  # the sum did drift off the grid
    assert np.array_equal(np.array(rows, dtype=float), reference)


@pytest.mark.parametrize("version", [2, 3])
def test_check_fmu_passes_the_exported_mpc_ukf_controller(fmus, version, capsys):
    assert main(["check-fmu", str(fmus[version])]) == 0
    out = capsys.readouterr().out
    platform = "linux64" if version == 2 else "x86_64-linux"
    assert f"binaries/{platform}/ScaraController.so" in out
    assert "step contract             PASS" in out and "exported functions        PASS" in out
    assert f"all {34 if version == 2 else 75} present" in out and "FAIL" not in out


@pytest.mark.parametrize("version", [2, 3])
def test_the_sources_build_with_a_c_compiler_alone(fmus, version, tmp_path):
    """``cc`` on ``sources/*.c`` with no include path (fmpy's headers out of reach) builds a binary that, loaded in
    place of the shipped one, gives the same commands."""
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    import zipfile

    with zipfile.ZipFile(fmus[version]) as z:
        z.extractall(tmp_path / "fmu")
    src = tmp_path / "fmu" / "sources"
    assert (src / "LICENSE-FMI-headers.txt").read_text().count("Redistribution and use") == 1
    env = {k: v for k, v in os.environ.items() if k not in ("CPATH", "C_INCLUDE_PATH")}
    lib = tmp_path / "ScaraController.so"
    cmd = [cc, "-shared", "-fPIC", "-O3", "-ffp-contract=off", "-o", str(lib), *sorted(map(str, src.glob("*.c"))),
           "-lm"]  # fmt: skip
    subprocess.run(cmd, check=True, env=env, cwd=tmp_path, capture_output=True)
    shipped = Slave(fmus[version])
    built = Slave(fmus[version], binary=lib)
    a, b = shipped.run(), built.run()
    shipped.close()
    built.close()
    assert np.array_equal(a, b) and np.any(a[:, :2] != 0.0)


# -- a damaged data file ---------------------------------------------------------------------------------------------
WIDTH = (8, 4, 1, 1)  # bytes per element of each record type: float64, int32, int8, uint8


def _records(blob: bytes) -> list[list]:
    """The data file's records (controller.export_data's layout): [name, type, count, data] each."""
    out, off = [], 8
    while off < len(blob):
        name = blob[off : off + 32].rstrip(b"\0").decode()
        typ, _, count = struct.unpack("<iiq", blob[off + 32 : off + 48])
        size = WIDTH[typ] * count
        out.append([name, typ, count, blob[off + 48 : off + 48 + size]])
        off += 48 + size + (-size % 8)
    return out


def _blob(records, magic=b"SCTRL001") -> bytes:
    parts = [magic]
    for name, typ, count, data in records:
        parts += [name.encode().ljust(32, b"\0"), struct.pack("<iiq", typ, 0, count), data, b"\0" * (-len(data) % 8)]
    return b"".join(parts)


def _instantiate(fmu: Path, blob: bytes, tmp_path: Path) -> list[str]:
    """Instantiate ``fmu`` with ``blob`` as its controller data; the error messages it logged (it must refuse)."""
    from fmpy import extract, read_model_description

    from cosim.fmu.controller import _Fmu

    md = read_model_description(str(fmu))
    unzip = extract(str(fmu), unzipdir=str(tmp_path / f"x{len(list(tmp_path.iterdir()))}"))
    (Path(unzip) / "resources" / "controller.bin").write_bytes(blob)
    log: list[tuple[int, str]] = []
    with pytest.raises(Exception, match="instantiate"):
        _Fmu(fmu, md, log=lambda st, msg: log.append((st, msg)), unzip=unzip)
    return [m for st, m in log if st == 3]


@pytest.fixture(scope="module")
def lti_fmu(tmp_path_factory):
    d = tmp_path_factory.mktemp("lti")
    return export_controller(ROOT / "scenarios" / "lti_switched_12bit.yaml", d / "lti.fmu", set={"duration": 0.05})


@pytest.mark.parametrize("kind", ["mpc", "lti"])
def test_a_short_or_damaged_data_record_is_refused_by_name(fmus, lti_fmu, kind, tmp_path):
    """Every array the controller reads at a sample's stride, one element short (the record's layout otherwise
    whole), is refused at instantiation with its name; so are a negative dimension and a count that would wrap
    the reader's arithmetic. Until then a short array was read past its end."""
    fmu = fmus[2] if kind == "mpc" else lti_fmu
    with zipfile.ZipFile(fmu) as z:
        blob = z.read("resources/controller.bin")
    records = _records(blob)
    assert _blob(records) == blob  # the layout read back exactly
    names = [r[0] for r in records]
    expected = {"mpc": {"mpc.G", "mpc.SzQ", "mpc.H", "mpc.DRE", "mpc.Qbar", "mpc.R0", "mpc.Q0", "mpc.C", "mpc.lb",
                        "mpc.ub", "mpc.u_star_stack", "mpc.x_star", "mpc.u_star", "mpc.quiet", "est.x_star",
                        "est.x_star_fine"},
                "lti": {"lti.a", "lti.b", "lti.u_star"}}[kind]  # fmt: skip
    assert expected <= set(names)
    dims = names.index(f"{kind}.dims")
    if kind == "mpc":  # the reference rows go past the last sample: those two are cut to one short of it
        n_samples = int(np.frombuffer(records[names.index("mpc.n_samples")][3], "<f8")[0])
        nx, nu = np.frombuffer(records[dims][3], "<i4")[:2]
        row = {"mpc.x_star": int(nx), "mpc.u_star": int(nu)}
    for name in sorted(expected):
        i = names.index(name)
        damaged = [list(r) for r in records]
        width = WIDTH[damaged[i][1]]
        keep = damaged[i][2] - 1
        if name in ("mpc.x_star", "mpc.u_star"):
            keep = n_samples * row[name] - 1
        damaged[i][2] = keep
        damaged[i][3] = damaged[i][3][: keep * width]
        errors = _instantiate(fmu, _blob(damaged), tmp_path)
        assert errors and f"controller data: {name} missing or too short" in errors[0], (name, errors)
    damaged = [list(r) for r in records]
    d = np.frombuffer(records[dims][3], "<i4").copy()
    d[2 if kind == "mpc" else 1] = -3  # the cost's outputs (MPC), the sections per motor (LTI)
    damaged[dims][3] = d.tobytes()
    errors = _instantiate(fmu, _blob(damaged), tmp_path)
    assert errors and "out of range" in errors[0], errors
    wrap = bytearray(blob)
    first = 8 + 32 + 8  # the first record's count
    wrap[first : first + 8] = struct.pack("<q", (1 << 63) // 8 + 1)  # 8 x count wraps to a small size
    errors = _instantiate(fmu, bytes(wrap), tmp_path)
    assert errors and errors[0].startswith("controller data:"), errors
