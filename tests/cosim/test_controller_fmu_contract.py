"""The exported controller FMU keeps its FMI contract in any master: a step of another size or from another time is
refused with Error and a logged reason, and changes nothing; ``cosim check-fmu`` passes it in both FMI versions;
its ``sources/`` build with a C compiler alone."""

import os
import re
import shutil
import subprocess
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
