from pathlib import Path

import pytest

from cosim.cli import main


def test_help_prints_versions(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "versions:" in out and "fmpy" in out and "numpy" in out


def test_no_command_and_bad_argument_exit_2(capsys):
    assert main([]) == 2
    with pytest.raises(SystemExit) as e:
        main(["run"])
    assert e.value.code == 2
    assert "cosim: error:" in capsys.readouterr().err


def test_build_fmu_bad_variant_exits_2(capsys):
    assert main(["build-fmu", "--variant", "nope"]) == 2
    assert "unknown FMU variant 'nope'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, key", [(["--miqp-instances", "-1"], "--miqp-instances"), (["--repeat", "0"], "--repeat")]
)
def test_bench_bad_counts_exit_2(capsys, args, key):
    assert main(["bench", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert key in err and "\n" not in err


def test_a_closed_pipe_ends_quietly():
    """``cosim validate FILE | head -1``: the reader leaves early; no traceback, exit 0."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    cmd = f"{sys.executable} -m cosim.cli validate scenarios/robustness_sweep.yaml | head -1"
    r = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], cwd=root, capture_output=True, text=True)
    assert r.stdout.startswith("# scenarios/robustness_sweep.yaml: a valid sweep")
    assert "Traceback" not in r.stderr and r.returncode == 0, r.stderr
