"""cosim cycle: the shortest time_scale per variant and wiring, searched over cases, resumable."""

from __future__ import annotations

import json
import math

import pytest
import yaml

import cosim
from cosim.cli import main

ARM = {
    "name": "arm_cycle",
    "duration": 1.6,
    "plant": {"fmu": "builtin", "step": 2.0e-4},
    "sensors": {"encoder_bits": 12},
    "trajectory": {"kind": "segments", "start": {"R": 0.455, "phi_deg": 180},
                   "segments": [{"name": "out", "duration": 0.9, "R": 0.85, "phi_deg": 180},
                                {"name": "hold", "duration": 0.5}]},
    "controller": {"kind": "lti", "amplifiers": [[1, 2]]},
    "specs": [{"name": "hold_error", "signal": "e_abs", "window": {"segment": "hold"}, "max": 1.0e-5}],
}  # fmt: skip
STUDY = {"base": "arm.yaml", "wirings": "partitions", "cases": {"offsets": 2, "payloads": [0.15]},
         "scales": {"slowest": 1.0, "fastest": 0.3, "coarse": 4, "tolerance": 0.05},
         "amplifier": {"a_per_v": 2.0, "price": 300}}  # fmt: skip


def write(tmp_path, study=None, arm=None):
    (tmp_path / "arm.yaml").write_text(yaml.safe_dump(arm or ARM))
    f = tmp_path / "cycle.yaml"
    f.write_text(yaml.safe_dump(study or STUDY))
    return f


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cycle")
    f = write(tmp)
    return f, cosim.cycle(f, out=tmp / "out", workers=2)


def test_the_answer_follows_from_the_scales_it_judged(study):
    """Every scale evaluated from the answer up held, the scale that failed lies below it within the tolerance,
    and the runs ran each search's own wiring and scale on the cases (offsets drawn per encoder, in the code)."""
    f, r = study
    t = r.table.set_index("wiring")
    assert set(t.index) == {json.dumps([[1, 2]]), json.dumps([[1], [2]])}
    for _, row in t.iterrows():
        held, failed = json.loads(row["scales_held"]), json.loads(row["scales_failed"])
        T = row["shortest_scale"]
        assert all(s >= T for s in held) and T in held and max(held) == 1.0
        if failed:
            assert max(failed) < T and (T - row["failed_at"]) <= 0.05 * T and row["fails_first"].startswith("hold_")
        else:
            assert T == 0.3  # the range's fastest held
    # one amplifier for both motors needs a slower cycle than one each
    assert t.loc[json.dumps([[1, 2]]), "shortest_scale"] > t.loc[json.dumps([[1], [2]]), "shortest_scale"]
    q = 2 * math.pi / 4096
    seen = set()
    for d in r.path.iterdir():
        if (d / "scenario.resolved.yaml").is_file():
            s = yaml.safe_load((d / "scenario.resolved.yaml").read_text())
            z = s["sensors"]["zero_offset_rad"]
            assert len(z) == 2 and z[0] != z[1] and all(0 <= v < q for v in z)
            seen.add((json.dumps(s["controller"]["amplifiers"]), s["trajectory"]["time_scale"]))
    for wiring, row in t.iterrows():
        judged = json.loads(row["scales_held"]) + json.loads(row["scales_failed"])
        assert {(wiring, s) for s in judged} <= seen


def test_a_second_call_reuses_every_run(study, capsys):
    f, r = study
    assert main(["cycle", str(f), "--out", str(r.path), "--workers", "2", "--quiet"]) == 0
    out = capsys.readouterr().out
    runs = int(r.table["runs"].sum())
    assert f"{runs} runs ({runs} reused)" in out
    assert "0.3 (cycle" in out


def test_none_in_the_range_stops_at_the_first_batch(tmp_path):
    arm = json.loads(json.dumps(ARM))
    arm["specs"][0]["max"] = 1.0e-9  # no scale can hold it
    f = write(tmp_path, {**STUDY, "wirings": [[[1, 2]]]}, arm)
    r = cosim.cycle(f, out=tmp_path / "out", workers=2)
    row = r.table.iloc[0]
    assert math.isnan(row["shortest_scale"]) and row["failed_at"] == 1.0 and row["runs"] == 2
    assert "none in the range" in (r.path / "cycle.md").read_text()


@pytest.mark.parametrize(
    ("study", "arm", "key"),
    [
        ({**STUDY, "wirings": "parts"}, None, "wirings"),
        ({**STUDY, "scales": {"slowest": 0.5, "fastest": 0.8}}, None, "scales.fastest"),
        ({**STUDY, "cases": {"offsets": 0}}, None, "cases.offsets"),
        (STUDY, {**ARM, "trajectory": {"kind": "extend_retract"}, "specs": []}, "base"),
        ({**STUDY, "wirings": [[[1, 3]]]}, None, "controller.amplifiers"),
    ],
)
def test_bad_cycle_files_exit_2_before_any_run(tmp_path, capsys, study, arm, key):
    f = write(tmp_path, study, arm)
    assert main(["cycle", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_a_folder_of_another_kind_is_refused(tmp_path, capsys):
    f = write(tmp_path)
    out = tmp_path / "o"
    out.mkdir()
    (out / "sweep.json").write_text("{}")
    assert main(["cycle", str(f), "--out", str(out), "--quiet"]) == 2
    assert "choose another --out" in capsys.readouterr().err


def test_the_front_and_the_table_of_every_wiring(study, capsys):
    """The front is, per variant and amplifier count, the wiring with the shortest cycle; the figure is drawn
    with the study and again by cosim report if it is missing; the report leads with it and the wiring table."""
    from cosim.studies.cycle_report import FIGURE, front

    f, r = study
    t = r.table
    fr = front(t)
    for _, row in fr.iterrows():
        same = t[(t["variant"] == row["variant"]) & (t["amplifiers"] == row["amplifiers"])]
        assert row["cycle_s"] == same["cycle_s"].min()
    assert sorted(fr["amplifiers"]) == [1, 2]  # one wiring each here: [[1, 2]] and [[1], [2]]
    assert fr.set_index("amplifiers").loc[1, "cycle_s"] > fr.set_index("amplifiers").loc[2, "cycle_s"]
    png = r.path / FIGURE
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    png.unlink()
    assert main(["report", str(r.path)]) == 0
    md = capsys.readouterr().out
    assert png.is_file() and md.index("## Every wiring") < md.index("## The searches")
    assert "| (1) (2) | 2 | 0.77 s | held to the range's fastest |" in md and "a1: switches / peak / RMS current" in md
    assert main(["report", str(r.path), "--format", "html"]) == 0
    assert "data:image/png;base64" in capsys.readouterr().out


def test_the_currents_are_the_worst_case_commands_at_the_answer(study):
    """Each amplifier's peak and RMS current is the largest over the answer's cases of its served commands (read
    back from the runs' time series) times the current per volt; the rating is the largest amplifier's; the
    wiring saves one amplifier per motor beyond the first on each, priced."""
    import pandas as pd

    f, r = study
    t = r.table.set_index("wiring")
    for wiring, row in t.iterrows():
        amps = json.loads(wiring)
        peak, rms = [0.0] * len(amps), [0.0] * len(amps)
        for d in r.path.iterdir():
            if not (d / "scenario.resolved.yaml").is_file():
                continue
            s = yaml.safe_load((d / "scenario.resolved.yaml").read_text())
            if json.dumps(s["controller"]["amplifiers"]) != wiring or s["trajectory"]["time_scale"] != row[
                    "shortest_scale"]:  # fmt: skip
                continue
            ts = pd.read_parquet(d / "timeseries.parquet")
            for a, motors in enumerate(amps):
                out = sum(ts[f"u{m}"].to_numpy() for m in motors)
                peak[a] = max(peak[a], float(abs(out).max()))
                rms[a] = max(rms[a], float((out**2).mean() ** 0.5))
        for a in range(len(amps)):
            assert row[f"amplifiers.i_peak_a.a{a + 1}"] == pytest.approx(2.0 * peak[a], rel=1e-12)
            assert row[f"amplifiers.i_rms_a.a{a + 1}"] == pytest.approx(2.0 * rms[a], rel=1e-12)
        assert row["rating_peak_a"] == pytest.approx(2.0 * max(peak), rel=1e-12) and peak[0] > 0
        assert row["amplifiers_saved"] == 2 - len(amps) and row["saved_cost"] == 300 * (2 - len(amps))
    md = (r.path / "cycle.md").read_text()
    assert "amplifier rating (peak / RMS)" in md and "| 1 of 2 (300) |" in md and "| 0 of 2 |" in md


def test_a_vendor_four_axis_fmu_gives_the_built_in_answer(tmp_path):
    """The docs' study on the four-axis plant loaded as a vendor's (other names, degrees, a mapping), shortened to
    one case and two scales: every scale judged gets the built-in plant's verdict, the answer is the same, and
    the vendor's runs ran its FMU to the built-in plant's numbers."""
    from pathlib import Path

    import pandas as pd

    root = Path(__file__).resolve().parents[2]
    study = yaml.safe_load((root / "docs" / "examples" / "vendor_cycle" / "cycle.yaml").read_text())
    study["base"] = str(root / "scenarios" / "scara4_pick_place.yaml")
    study["cases"] = {"offsets": 1, "payloads": [0.15]}
    study["scales"] = {"slowest": 1.0, "fastest": 0.6, "coarse": 2, "tolerance": 0.1}
    f = tmp_path / "cycle.yaml"
    f.write_text(yaml.safe_dump(study))
    r = cosim.cycle(f, out=tmp_path / "out", workers=2)
    t = r.table.set_index("variant")
    for col in ("shortest_scale", "scales_held", "scales_failed"):
        assert t.loc["vendor", col] == t.loc["builtin", col], col
    runs: dict[tuple, dict] = {}
    for d in r.path.iterdir():
        if (d / "scenario.resolved.yaml").is_file():
            s = yaml.safe_load((d / "scenario.resolved.yaml").read_text())
            runs[(s["plant"]["fmu"], s["trajectory"]["time_scale"])] = d
    scales = {k[1] for k in runs}
    assert len(runs) == 2 * len(scales) >= 4 and {k[0] for k in runs} == {"builtin", "builtin:vendor-demo"}
    s = max(scales)
    a = pd.read_parquet(runs[("builtin", s)] / "timeseries.parquet")
    b = pd.read_parquet(runs[("builtin:vendor-demo", s)] / "timeseries.parquet")
    cols = [c for c in a.columns if c.startswith(("theta", "z", "psi", "e_"))]
    pd.testing.assert_frame_equal(b[cols], a[cols], rtol=1e-9, atol=1e-12)


def test_a_controller_that_reads_no_encoder_is_judged_on_one_offset_set(tmp_path):
    """The MPC on the plant's state runs the same at every encoder offset: its searches judge each scale on one
    offset set per payload, the LTI's on all three; the file's header says so."""
    study = {**STUDY, "wirings": [[[1, 2]]], "cases": {"offsets": 3, "payloads": [0.15]},
             "variants": {"lti": {}, "mpc_full_state": {"controller": {"kind": "mpc",
                                                                      "estimator": {"kind": "full_state"}}}},
             "scales": {"slowest": 1.0, "fastest": 0.6, "coarse": 2, "tolerance": 0.2}}  # fmt: skip
    r = cosim.cycle(write(tmp_path, study), out=tmp_path / "out", workers=2)
    t = r.table.set_index("variant")
    judged = {v: len(json.loads(t.loc[v, "scales_held"]) + json.loads(t.loc[v, "scales_failed"])) for v in t.index}
    assert t.loc["mpc_full_state", "runs"] == judged["mpc_full_state"]  # one case a scale
    assert t.loc["lti", "runs"] > judged["lti"]  # its three offset sets (up to the first failure)
    assert "1 for mpc_full_state: it does not read the encoders" in (r.path / "cycle.md").read_text()


def test_the_bundled_bill_of_materials_study_validates(capsys):
    """scenarios/bom_sweep.yaml: 15 wirings x six variants, 16 cases a scale, valid before any run."""
    from pathlib import Path

    f = Path(__file__).resolve().parents[2] / "scenarios" / "bom_sweep.yaml"
    assert main(["validate", str(f)]) == 0
    assert "90 searches (variant x wiring), 16 cases a scale" in capsys.readouterr().out


@pytest.mark.parametrize(("name", "searches"), [("cycle.yaml", 20), ("payload.yaml", 5)])
def test_the_sensitivity_studies_validate(capsys, name, searches):
    """docs/examples/bom_sensitivity: the lead, friction and payload variants, valid before any run."""
    from pathlib import Path

    f = Path(__file__).resolve().parents[2] / "docs" / "examples" / "bom_sensitivity" / name
    assert main(["validate", str(f)]) == 0
    assert f"{searches} searches (variant x wiring), 2 cases a scale" in capsys.readouterr().out


def test_the_amplifier_columns_are_the_shown_variants_own():
    """A table of some variants shows the currents of those variants' answers, not another variant's."""
    import pandas as pd

    from cosim.studies.cycle_report import wiring_table

    w = json.dumps([[1, 2]])
    rows = [{"variant": v, "wiring": w, "amplifiers": 1, "cycle_s": c, "failed_at": 0.5, "fails_first": "x",
             "finished": True, "amplifiers.switch_rate_hz.a1": 100.0, "amplifiers.i_peak_a.a1": peak,
             "amplifiers.i_rms_a.a1": 1.0, "rating_peak_a": peak, "rating_rms_a": 1.0, "amplifiers_saved": 1,
             "saved_cost": float("nan")} for v, c, peak in (("a", 2.0, 3.0), ("b", 1.5, 7.0))]  # fmt: skip
    t = pd.DataFrame(rows)
    assert "| 100/s, 7 A / 1 A | 7 A / 1 A | 1 of 2 |" in wiring_table(t, variants=["b"])
    assert "| 100/s, 3 A / 1 A | 3 A / 1 A | 1 of 2 |" in wiring_table(t)  # the first variant with an answer


def test_one_pool_of_workers_serves_every_batch(tmp_path, monkeypatch):
    """A cycle study's batches (a scale's cases, the workers' number at a time) go to one pool of workers, or
    one Dask cluster, for the whole study: not one started per batch (a local Dask cluster takes seconds)."""
    from cosim.studies.executor import RunExecutor

    pools = []
    real = RunExecutor._new_pool

    def counted(self, workers):
        pools.append(workers)
        return real(self, workers)

    monkeypatch.setattr(RunExecutor, "_new_pool", counted)
    f = write(tmp_path, {**STUDY, "wirings": [[[1], [2]]], "scales": {"slowest": 1.0, "fastest": 0.5, "coarse": 2}})
    r = cosim.cycle(f, out=tmp_path / "out", workers=2)
    assert r.table.iloc[0]["runs"] == 4 and pools == [2]  # two scales of two cases: two batches, one pool
