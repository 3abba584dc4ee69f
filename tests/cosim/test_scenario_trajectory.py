"""The segments trajectory: its one-line errors (key, value, what was expected), segment windows resolved to
seconds, the lift and the hand refused on the two-axis arm, and a two-axis segments run equal to the same motion
as waypoints."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import cosim
from cosim.cli import main
from cosim.scenario import parse_scenario
from tests.cosim.test_scenario import err

PICK_PLACE = Path(__file__).resolve().parents[2] / "scenarios" / "scara4_pick_place.yaml"
BASE = yaml.safe_load(PICK_PLACE.read_text())


def changed(edit):
    d = copy.deepcopy(BASE)
    edit(d)
    return d




@pytest.mark.parametrize(
    ("edit", "key", "what"),
    [
        (lambda d: d["trajectory"]["segments"].append({"name": "extend", "duration": 0.1}),
         r"trajectory\.segments\[9\]\.name", "names segments[1] already"),
        (lambda d: d["trajectory"]["segments"][1].update(R=5.0), r"trajectory\.segments\[1\]\.R", "out of reach"),
        (lambda d: d["trajectory"]["start"].update(R=5.0), r"trajectory\.start\.R", "out of reach"),
        (lambda d: d["trajectory"]["segments"][1].update(theta1_deg=10.0), r"trajectory\.segments\[1\]\.R",
         "not both"),
        (lambda d: d["trajectory"]["segments"][1].pop("phi_deg"), r"trajectory\.segments\[1\]\.phi_deg",
         "come together"),
        (lambda d: d["trajectory"]["segments"][1].update(duration=-1), r"trajectory\.segments\[1\]\.duration",
         "greater than 0"),
        (lambda d: d["trajectory"]["segments"][1].update(name="1 bad"), r"trajectory\.segments\[1\]\.name",
         "letters, digits and '_'"),
        (lambda d: d["trajectory"]["segments"][1].update(zz=1), r"trajectory\.segments\[1\]\.zz", "did you mean 'z'"),
        (lambda d: d["trajectory"].pop("start"), r"trajectory\.start", "required key is missing"),
        (lambda d: d["specs"][2].update(window={"segment": "place_dwel"}), r"specs\[2\]\.window\.segment",
         "did you mean 'place_dwell'"),
        (lambda d: d.update(trajectory={"kind": "extend_retract"}), r"specs\[0\]\.window\.segment",
         "needs trajectory kind: segments"),
        (lambda d: d.update(plant={"model": "scara"}, sensors={"encoder_bits": 12},
                            controller={"kind": "lti", "amplifiers": [[1, 2]]}, specs=[]),
         r"trajectory\.start\.z", "plant.model: scara4"),
    ],
)  # fmt: skip
def test_bad_segments_are_one_line_errors(edit, key, what):
    assert what in err(changed(edit), key)


def test_a_bad_segment_exits_2_with_one_line_before_any_work(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(changed(lambda d: d["specs"][2].update(window={"segment": "nowhere"}))))
    assert main(["run", str(bad), "--out", str(tmp_path / "r")]) == 2
    msg = capsys.readouterr().err.strip().splitlines()
    assert len(msg) == 1 and "specs[2].window.segment" in msg[0] and "nowhere" in msg[0]
    assert not (tmp_path / "r").exists()


def test_segment_windows_are_the_segments_seconds():
    scn = parse_scenario(BASE)
    spans = scn.trajectory.spans()
    assert spans["place_dwell"] == pytest.approx((1.15, 1.45)) and spans["pick_dwell"] == pytest.approx((2.65, 2.95))
    by_name = {s.name: s for s in scn.specs}
    assert by_name["place_xy"].span == spans["place_dwell"] and by_name["extend_line"].span == spans["extend"]
    assert scn.resolved()["specs"][2]["window"] == {"segment": "place_dwell"}  # the file's form is kept


def test_two_axis_segments_are_the_same_motion_as_waypoints(tmp_path):
    """On the two-axis arm, segments that move only the arm give the waypoints' run, bit for bit."""
    common = {"duration": 1.6, "controller": {"kind": "lti", "amplifiers": [[1, 2]]}}
    seg = {"name": "s", "trajectory": {"kind": "segments", "start": {"R": 0.455, "phi_deg": 180},
                                       "segments": [{"name": "out", "duration": 0.9, "R": 0.85, "phi_deg": 180},
                                                    {"name": "hold", "duration": 0.5}]}, **common}  # fmt: skip
    way = {"name": "w", "trajectory": {"kind": "waypoints", "points": [{"t": 0.0, "R": 0.455, "phi_deg": 180},
                                                                       {"t": 0.9, "R": 0.85, "phi_deg": 180}]},
           **common}  # fmt: skip
    a = cosim.run(cosim.load_scenario(seg), out=tmp_path / "a").timeseries
    b = cosim.run(cosim.load_scenario(way), out=tmp_path / "b").timeseries
    for col in ("theta_m1", "theta_m2", "u1", "u2", "x_load_ref", "y_load_ref"):
        assert np.array_equal(a[col].to_numpy(), b[col].to_numpy()), col
    assert abs(a["x_load_ref"].iloc[-1] + 0.85) < 1e-12 and math.isfinite(a["e_abs"].max())


def test_time_scale_stretches_the_moves_and_keeps_the_dwells():
    """time_scale multiplies the durations of the segments that move an axis; the dwells keep theirs, spec windows
    follow their segments, and the reference makes the same moves faster (peak rate over the scale)."""
    from cosim.runner import controller_for

    base = parse_scenario(BASE)
    fast = parse_scenario(changed(lambda d: d["trajectory"].update(time_scale=0.8)))
    one = parse_scenario(changed(lambda d: d["trajectory"].update(time_scale=1.0)))
    assert one.trajectory.spans() == base.trajectory.spans()  # the default, exactly
    for seg in base.trajectory.segments:
        a, b = base.trajectory.spans()[seg.name], fast.trajectory.spans()[seg.name]
        assert b[1] - b[0] == pytest.approx((a[1] - a[0]) * (0.8 if seg.moves else 1.0)), seg.name
    dwells = [s.name for s in base.trajectory.segments if not s.moves]
    assert {"place_dwell", "pick_dwell"} <= set(dwells) and "extend" not in dwells
    assert {s.name: s.span for s in fast.specs}["place_xy"] == fast.trajectory.spans()["place_dwell"]
    # the same poses, reached sooner: the joints at the end of each move agree, and the rates peak 1/0.8 higher
    ra, rb = (controller_for(s).reference for s in (base, fast))
    for name in ("extend", "place_descent"):
        ka, kb = (round(s.trajectory.spans()[name][1] / r.dt) for s, r in ((base, ra), (fast, rb)))
        assert np.allclose(ra.x_star[ka, :4], rb.x_star[kb, :4], atol=1e-9), name
    n = len(ra.x_star) // 2
    peak = np.abs(ra.x_star[:n, 8]).max(), np.abs(rb.x_star[:n, 8]).max()  # theta1's rate over the extend
    assert peak[1] == pytest.approx(peak[0] / 0.8, rel=1e-3)


@pytest.mark.parametrize("value", [0, -1, 200, "fast"])
def test_a_bad_time_scale_is_one_line(value):
    assert "time_scale" in err(changed(lambda d: d["trajectory"].update(time_scale=value)), r"trajectory\.time_scale")
