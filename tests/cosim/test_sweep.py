"""Sweeps: expansion, validation, resume, the table."""

from pathlib import Path

import pandas as pd
import pytest

import cosim
from cosim.cli import main
from cosim.errors import InputError
from cosim.studies.sweep import expand_sweep

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def write(tmp_path, text):
    f = tmp_path / "sweep.yaml"
    f.write_text(text.replace("BASE", str(SCENARIOS / "lti_switched_12bit.yaml")))
    return f


def test_grid_where_variants_and_draws(tmp_path):
    f = write(
        tmp_path,
        """
base: BASE
set: {duration: 0.2}
variants: {a: {}, b: {controller: {sharing: false}}}
grid: {controller.lti.gain_scale: [0.5, 1.0, 2.0], sensors.encoder_bits: [12, 16]}
where: "controller.lti.gain_scale >= 1.0 and sensors.encoder_bits == 12 or controller.lti.gain_scale < 0.6"
montecarlo:
  draws: 3
  seed: 7
  vary:
    plant.parameters.M_L: {uniform: [0.0, 0.3]}
    plant.parameters.k1: {scale_uniform: [0.9, 1.1]}
    plant.parameters.F_c2: {same_as: plant.parameters.M_L}
""",
    )
    runs, _ = expand_sweep(f)
    # 2 variants x (2 points kept by the where for gain >= 1 at 12 bit + 2 for gain 0.5) x 3 draws
    assert len(runs) == 2 * 4 * 3
    assert len({r.hash for r in runs}) == len(runs)
    for r in runs:
        p = r.data["plant"]["parameters"]
        assert 0.0 <= p["M_L"] <= 0.3 and 0.9 * 2e4 <= p["k1"] <= 1.1 * 2e4 and p["F_c2"] == p["M_L"]
    again, _ = expand_sweep(f)
    assert [r.hash for r in again] == [r.hash for r in runs]  # same seed, same draws
    assert runs[0].data["plant"]["parameters"] == runs[3 * 0].data["plant"]["parameters"]
    assert runs[0].labels["variant"] == "a" and runs[-1].labels["variant"] == "b"


@pytest.mark.parametrize(
    "text, match",
    [
        ("base: BASE\ngrid: {controller.rate_hz: [3000]}\n", "controller.rate_hz: 3000 does not divide"),
        ("base: BASE\nwhere: \"__import__('os')\"\ngrid: {duration: [0.2]}\n", "where"),
        ('base: BASE\nwhere: "controller.mpc.N > 1"\ngrid: {duration: [0.2]}\n', "not a swept key"),
        ("base: BASE\ngridd: {duration: [0.2]}\n", "gridd: unknown key"),
        ("base: BASE\nmontecarlo: {draws: 1, vary: {plant.parameters.k1: {normal: [0, 1]}}}\n", "normal: unknown key"),
    ],
)
def test_bad_sweeps_are_refused_before_anything_runs(tmp_path, text, match):
    with pytest.raises(InputError, match=match):
        expand_sweep(write(tmp_path, text))


def test_sweep_runs_once_and_resumes(tmp_path, capsys):
    f = write(
        tmp_path,
        "base: BASE\nset: {duration: 0.2}\ngrid: {controller.lti.gain_scale: [0.8, 1.0], sensors.encoder_bits: [12]}\n"
        "pivot: {index: controller.lti.gain_scale, columns: sensors.encoder_bits, "
        "value: abs_error_mean_m, scale: 1.0e6, name: table}\n",
    )
    out = tmp_path / "out"
    result = cosim.sweep(f, out=out, workers=2)
    table = result.table
    assert result.passed and len(table) == 2 and not table["reused"].any()
    for name in ("sweep.parquet", "sweep.csv", "sweep.md", "table.csv", "table.md", "table.png"):
        assert (out / name).is_file()
    page = (out / "sweep.md").read_text()  # a title, the pivot before the runs, and the runs in a screen's width
    assert page.startswith(f"# Sweep {f.stem}\n") and page.index("## table") < page.index("| run |")
    header = next(line for line in page.splitlines() if line.startswith("| run |"))
    assert header.count("|") - 1 <= 10 and "controller.lti.gain_scale" in header and "spec." in header
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    assert len(stamps) == 2
    again = cosim.sweep(f, out=out, workers=2)
    table2 = again.table
    assert again.passed and table2["reused"].all()
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")} == stamps  # nothing ran again
    pd.testing.assert_frame_equal(
        table.drop(columns=["reused", "wall_s", "controller_p99_us"]),
        table2.drop(columns=["reused", "wall_s", "controller_p99_us"]),
    )
    # through the CLI, a failing spec somewhere gives exit 1 and the sweep still completes every run
    f3 = write(
        tmp_path,
        "base: BASE\nset: {duration: 0.2, specs: [{name: t, signal: e_abs, max: 1.0e-9}]}\n"
        "grid: {controller.lti.gain_scale: [1.0]}\n",
    )
    assert main(["sweep", str(f3), "--out", str(tmp_path / "o3"), "--quiet", "--workers", "1"]) == 1
    assert "1 runs: 1 completed" in capsys.readouterr().out


def test_sweep_runs_leave_figures_to_cosim_report(tmp_path, capsys):
    f = write(tmp_path, "base: BASE\nset: {duration: 0.2}\ngrid: {controller.lti.gain_scale: [1.0]}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(f), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    (run,) = [p.parent for p in out.glob("*/summary.json")]
    assert (run / "report.md").is_file() and not list(run.glob("figures/*.png"))
    assert main(["report", str(run)]) == 0  # renders the missing figures on demand
    expected = {"path", "joints", "abs_error", "line_error", "commands", "step_times"}  # LTI: no estimator
    assert {p.stem for p in run.glob("figures/*.png")} == expected
    assert "figures/abs_error.png" in (run / "report.md").read_text()
    assert main(["sweep", str(f), "--out", str(tmp_path / "o2"), "--quiet", "--workers", "1", "--figures"]) == 0
    assert len(list((tmp_path / "o2").glob("*/figures/abs_error.png"))) == 1


def test_dask_local_cluster_gives_the_same_table_as_local_processes(tmp_path):
    f = write(
        tmp_path,
        "base: BASE\nset: {duration: 0.2}\ngrid: {controller.lti.gain_scale: [0.8, 1.2]}\n"
        "montecarlo: {draws: 2, seed: 3, vary: {plant.parameters.M_L: {uniform: [0.0, 0.3]}}}\n",
    )
    local = cosim.sweep(f, out=tmp_path / "local", workers=2).table
    dask = cosim.sweep(f, out=tmp_path / "dask", scheduler="local:2").table
    drop = ["reused", "wall_s", "controller_p99_us"]
    assert len(local) == 4
    pd.testing.assert_frame_equal(local.drop(columns=drop), dask.drop(columns=drop))


def test_compare_catches_a_degraded_run_and_passes_an_identical_one(tmp_path, capsys):
    base, same, bad = (tmp_path / n for n in ("base", "same", "bad"))
    scn = str(SCENARIOS / "lti_12bit.yaml")
    for d, extra in ((base, []), (same, []), (bad, ["--set", "controller.lti.gain_scale=0.5"])):
        assert main(["run", scn, "--out", str(d), "--quiet", "--set", "duration=1.0", *extra]) in (0, 1)
    assert main(["compare", str(same), str(base)]) == 0
    assert "no regression" in capsys.readouterr().out
    assert main(["compare", str(bad), str(base)]) == 1
    out = capsys.readouterr().out
    assert "| abs_error_mean_m |" in out and "REGRESSION" in out
    assert main(["compare", str(tmp_path / "nope"), str(base)]) == 2


def test_pass_rate_counts_only_evaluated_runs(tmp_path):
    from cosim.studies.sweep import pass_rates

    table = pd.DataFrame(
        {
            "status": ["completed"] * 3,
            "passed": [True, False, True],
            "pass.line_error": [True, False, True],
            "pass.abs_error_extended": [True, None, None],  # evaluated in one run only
            "pass.abs_error_retracted": [None, None, None],  # a window outside every run
        }
    )
    r = pass_rates(table).iloc[0]
    assert r["pass_rate.line_error"] == pytest.approx(2 / 3)
    assert r["pass_rate.abs_error_extended"] == 1.0
    assert r["pass_rate.abs_error_retracted"] == "skipped"


def test_summary_and_report_show_one_wall_time(tmp_path):
    import json
    import re

    out = tmp_path / "run"
    assert (
        main(["run", str(SCENARIOS / "lti_switched_12bit.yaml"), "--quiet", "--out", str(out), "--set", "duration=0.2"])
        == 0
    )
    wall = json.loads((out / "summary.json").read_text())["timing"]["wall_s"]
    for name in ("report.md", "report.html"):
        shown = re.search(r"wall / simulated time[^0-9]*([0-9.]+) s", (out / name).read_text())
        assert shown and float(shown.group(1)) == pytest.approx(wall, abs=0.005), name


def test_the_wiring_shorthand_gives_the_plants_partitions(tmp_path):
    """controller.amplifiers: partitions is every wiring of the variant's plant: 15 for the four-axis machine, 2
    for the arm; {partitions: M} those with M amplifiers. Bad counts are one-line errors naming the key."""
    f = tmp_path / "w.yaml"
    f.write_text(f"base: {SCENARIOS / 'lti_switched_12bit.yaml'}\n"
                 f"variants: {{arm: {{}}, four: {{base: {SCENARIOS / 'scara4_pick_place.yaml'}}}}}\n"
                 "grid: {controller.amplifiers: partitions}\n")  # fmt: skip
    runs, _ = expand_sweep(f)
    arm = [r.labels["controller.amplifiers"] for r in runs if r.labels["variant"] == "arm"]
    four = [r.labels["controller.amplifiers"] for r in runs if r.labels["variant"] == "four"]
    assert arm == [[[1, 2]], [[1], [2]]] and len(four) == 15 and [[1, 2], [3, 4]] in four
    assert all(r.data["controller"]["amplifiers"] == r.labels["controller.amplifiers"] for r in runs)
    f.write_text(f"base: {SCENARIOS / 'scara4_pick_place.yaml'}\ngrid: {{controller.amplifiers: {{partitions: 2}}}}\n")
    assert len(expand_sweep(f)[0]) == 7
    for bad, match in (("{partitions: 5}", "expected counts in 1..4"), ("parts", "partitions or"),
                       ("{partitions: [2, 0]}", "partitions or")):  # fmt: skip
        f.write_text(f"base: {SCENARIOS / 'scara4_pick_place.yaml'}\ngrid: {{controller.amplifiers: {bad}}}\n")
        with pytest.raises(InputError, match=match) as e:
            expand_sweep(f)
        assert "grid.controller.amplifiers" in str(e.value)
    f.write_text(f"base: {SCENARIOS / 'lti_switched_12bit.yaml'}\ngrid: {{duration: partitions}}\n")
    with pytest.raises(InputError, match="grid.duration: expected a non-empty list"):
        expand_sweep(f)


def test_a_variant_or_grid_point_that_changes_the_controllers_kind(tmp_path):
    """As with --set controller.kind=lti: the base's blocks of the other kinds are left behind, so an MPC
    scenario's variant can be the switched LTI without restating the base."""
    f = tmp_path / "k.yaml"
    f.write_text(f"base: {SCENARIOS / 'mpc_ukf_switched_12bit.yaml'}\nset: {{duration: 0.2}}\n"
                 "variants: {mpc: {}, lti: {controller: {kind: lti}}}\n"
                 "grid: {controller.rate_hz: [1000]}\n")  # fmt: skip
    runs, _ = expand_sweep(f)
    by = {r.labels["variant"]: r.data["controller"] for r in runs}
    assert by["lti"]["kind"] == "lti" and by["lti"].get("mpc") is None and by["lti"].get("estimator") is None
    assert by["mpc"]["kind"] == "mpc" and by["mpc"]["mpc"]["Ns"] == 3


def test_the_longest_runs_start_first():
    """The Table 2 sweep's runs ordered by expected cost: the largest horizon and set first, the shortest last,
    whatever the grid's order; a controller without an MPC by its duration alone."""
    from cosim.studies.sweep import expand_sweep, expected_cost

    runs, _ = expand_sweep(SCENARIOS / "table2_sweep.yaml")
    order = sorted(runs, key=lambda r: -expected_cost(r.data))
    point = [(r.data["controller"]["mpc"]["N"], r.data["controller"]["mpc"]["Ns"]) for r in order]
    assert point[0] == (15, 10) and point[-1] == (1, 0)
    lti = {"duration": 2.0, "controller": {"kind": "lti", "mpc": {"N": 10, "Ns": 3}}}
    assert expected_cost(lti) == 2.0 < expected_cost({"duration": 2.0, "controller": {"mpc": {"N": 1, "Ns": 0}}})


def test_the_payload_estimate_example_validates(capsys):
    """docs/examples/payload_estimate_16bit.yaml: the told and the estimating filter and the true state on the
    same 96 cases."""
    from pathlib import Path

    f = Path(__file__).resolve().parents[2] / "docs" / "examples" / "payload_estimate_16bit.yaml"
    assert main(["validate", str(f)]) == 0
    assert "a valid sweep of 288 runs" in capsys.readouterr().out


def test_the_mpc_against_lti_examples_validate_and_run_the_tuned_overlay(capsys):
    """docs/examples/mpc_vs_lti_12bit: the offsets the tuning did not score (48 runs) and 16 more offsets x three
    payloads (144); the tuned variant of each is exactly the overlay users run (``tuned.yaml``)."""
    from pathlib import Path

    import yaml

    d = Path(__file__).resolve().parents[2] / "docs" / "examples" / "mpc_vs_lti_12bit"
    overlay = yaml.safe_load((d / "tuned.yaml").read_text())
    for name, n in (("offsets.yaml", 48), ("held_out.yaml", 144)):
        assert main(["validate", str(d / name)]) == 0
        assert f"a valid sweep of {n} runs" in capsys.readouterr().out
        tuned = yaml.safe_load((d / name).read_text())["variants"]["tuned"]
        assert {k: v for k, v in tuned.items() if k != "base"} == overlay, name


def test_the_held_out_robustness_seeds_are_the_bundled_distribution_at_another_seed(capsys):
    """docs/examples/robustness_held_out: seeds 2-4 of the robustness sweep's own distribution, each crossed with
    0, 1/3 and 2/3 of a 12-bit code; their five variants are the bundled sweep's commissioned, friction-tracking
    variants exactly, so what they measure is the seed and the offset, not another controller."""
    from pathlib import Path

    import numpy as np
    import yaml

    root = Path(__file__).resolve().parents[2]
    bundled = yaml.safe_load((root / "scenarios" / "robustness_sweep.yaml").read_text())
    code = 2 * np.pi / 2**12  # a 12-bit code
    for seed in (2, 3, 4):
        f = root / "docs" / "examples" / "robustness_held_out" / f"seed{seed}.yaml"
        assert main(["validate", str(f)]) == 0
        assert "a valid sweep of 300 runs" in capsys.readouterr().out  # 5 variants x 3 offsets x 20 draws
        held = yaml.safe_load(f.read_text())
        assert held["montecarlo"]["seed"] == seed != bundled["montecarlo"]["seed"]
        assert held["montecarlo"]["vary"] == bundled["montecarlo"]["vary"]
        assert held["montecarlo"]["draws"] == bundled["montecarlo"]["draws"]
        for mine, theirs in (
            ("identified_friction", "mpc_ukf_identified_friction"),
            ("identified_friction_dither", "mpc_ukf_identified_friction_dither"),
            ("identified_friction_imm", "mpc_ukf_identified_friction_imm"),
            ("identified_friction_imm_dither", "mpc_ukf_identified_friction_imm_dither"),
            ("identified_friction_tuned", "mpc_ukf_identified_friction_tuned"),
        ):
            assert held["variants"][mine]["controller"] == bundled["variants"][theirs]["controller"], (f, mine)
        offsets = held["grid"]["sensors.zero_offset_rad"]
        np.testing.assert_allclose(offsets, [0.0, code / 3, 2 * code / 3], rtol=1e-6)
