"""Scenario validation: every bad input is one line naming file, key and value."""

import json

import pytest

from cosim.errors import InputError
from cosim.scenario import parse_scenario, scenario_hash
from cosim.scenario_files import apply_overrides, load_scenario

BASE = {
    "name": "t",
    "duration": 1.0,
    "trajectory": {"kind": "extend_retract"},
    "controller": {"kind": "lti", "sharing": True},
}


def err(data, match):
    with pytest.raises(InputError, match=match) as info:
        parse_scenario(data, file="x.yaml")
    msg = str(info.value)
    assert msg.startswith("x.yaml: ") and "\n" not in msg
    return msg


def test_defaults_resolved():
    s = parse_scenario(BASE)
    assert s.controller.rate_hz == 5000 and s.controller.lti.kp == [1.26, 0.81] and s.controller.lti.notch_hz == 48.5
    assert s.sensors.encoder_bits == 12 and s.plant.step == 2e-4
    mpc = parse_scenario(apply_overrides(BASE, {"controller": {"kind": "mpc"}}))
    assert (
        mpc.controller.rate_hz == 1000 and mpc.controller.mpc.N == 10 and mpc.controller.estimator.kind == "full_state"
    )


def test_resolved_scenario_round_trips_and_hash_is_stable():
    s = parse_scenario(BASE)
    again = parse_scenario(s.resolved())
    assert again.resolved() == s.resolved()
    assert scenario_hash(s.resolved()) == scenario_hash(again.resolved())
    other = parse_scenario(apply_overrides(BASE, {"duration": 2.0}))
    assert scenario_hash(other.resolved()) != scenario_hash(s.resolved())


def test_misspelt_key():
    msg = err(apply_overrides(BASE, {"controller.sharring": True}), "controller.sharring: unknown key")
    assert "x.yaml: controller.sharring" in msg


def test_rate_that_does_not_divide():
    err(
        apply_overrides(BASE, {"controller.rate_hz": 3000}),
        r"controller.rate_hz: 3000 does not divide the plant rate 5000 Hz.*expected one of 5000, 2500",
    )


def test_block_that_does_not_apply():
    err(apply_overrides(BASE, {"controller.mpc": {"N": 5}}), "controller.mpc: this block does not apply")


def test_wrong_types_and_ranges():
    err(apply_overrides(BASE, {"duration": "long"}), r"duration: .*number.*\(got 'long'\)")
    err(apply_overrides(BASE, {"duration": -1}), r"duration: .*greater than 0 \(got -1\)")
    err(apply_overrides(BASE, {"sensors.encoder_bits": 0}), "sensors.encoder_bits")
    err(
        apply_overrides(BASE, {"sensors": {"encoder_bits": 16, "resolution_rad": 1e-4}}),
        "sensors.resolution_rad: give encoder_bits or",
    )
    assert parse_scenario(apply_overrides(BASE, {"sensors.resolution_rad": 1e-4})).sensors.resolution == 1e-4
    err(apply_overrides(BASE, {"specs": [{"name": "a", "signal": "e_abs"}]}), r"specs\[0\]: give exactly one")
    err(apply_overrides(BASE, {"specs": [{"name": "a", "signal": "e_foo", "max": 1}]}), r"specs\[0\].signal")
    err({k: v for k, v in BASE.items() if k != "duration"}, "duration: required key is missing")


def test_waypoint_errors_name_the_point():
    tr = {"kind": "waypoints", "points": [{"t": 0, "R": 0.5, "phi_deg": 180}, {"t": 0.5, "R": 0.6}]}
    err(apply_overrides(BASE, {"trajectory": tr}), r"trajectory.points\[1\].phi_deg: required key is missing")
    tr["points"][1] = {"t": 0.0, "R": 0.6, "phi_deg": 180}
    err(apply_overrides(BASE, {"trajectory": tr}), r"trajectory.points\[1\].t: 0.0 must be greater")


def test_set_overrides_are_validated_the_same_way(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("name: t\nduration: 1.0\ntrajectory: {kind: extend_retract}\ncontroller: {kind: lti}\n")
    s, _ = load_scenario(f, ["controller.rate_hz=1000", "sensors.encoder_bits=16"])
    assert s.controller.rate_hz == 1000 and s.sensors.encoder_bits == 16
    with pytest.raises(InputError, match="controller.rate_hz: 3000"):
        load_scenario(f, ["controller.rate_hz=3000"])
    with pytest.raises(InputError, match="expected KEY=VALUE"):
        load_scenario(f, ["controller.rate_hz"])


def test_bad_yaml_and_missing_file(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        load_scenario(tmp_path / "nope.yaml")
    f = tmp_path / "bad.yaml"
    f.write_text("name: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_scenario(f)


def test_set_indexes_lists_and_takes_the_schema_default_first():
    mpc = apply_overrides(BASE, {"controller.kind": "mpc"})
    s = parse_scenario(apply_overrides(mpc, ["controller.mpc.R.0=1e-4"]))
    assert s.controller.mpc.R == [1e-4, 8.0e-5]  # the other element is the schema's default
    four = apply_overrides(mpc, {"plant.model": "scara4", "controller.amplifiers": [[1, 2], [3, 4]]})
    s = parse_scenario(apply_overrides(four, ["controller.mpc.Q.3=7"]))
    assert s.controller.mpc.Q == [100.0, 80.0, 5.0, 7.0]  # the four-axis machine's defaults
    s = parse_scenario(apply_overrides(BASE, ["controller.lti.kp.1=0.5"]))
    assert s.controller.lti.kp == [1.26, 0.5]
    with pytest.raises(InputError, match=r"controller.mpc.R.2: expected a list index 0..1"):
        apply_overrides(mpc, ["controller.mpc.R.2=1"])
    with pytest.raises(InputError, match="duration.x: cannot set inside a float"):
        apply_overrides(BASE, ["duration.x=1"])


def test_overlay_then_set(tmp_path):
    scn = tmp_path / "s.yaml"
    import yaml

    scn.write_text(yaml.safe_dump(BASE))
    ov = tmp_path / "best.yaml"
    ov.write_text("controller.lti.integrator_hz: 4.0\nduration: 2.0\ncontroller: {lti: {notch_hz: 50.0}}\n")
    s, _ = load_scenario(scn, ["duration=0.5"], overlay=ov)
    assert s.duration == 0.5 and s.controller.lti.integrator_hz == 4.0 and s.controller.lti.notch_hz == 50.0
    ov.write_text("controller.lti.integrator_hzz: 4.0\n")
    with pytest.raises(InputError, match="controller.lti.integrator_hzz: unknown key"):
        load_scenario(scn, overlay=ov)
    ov.write_text("[1, 2]\n")
    with pytest.raises(InputError, match="best.yaml: expected a mapping"):
        load_scenario(scn, overlay=ov)


def test_exponent_without_a_dot_is_a_number(tmp_path):
    """YAML 1.1 reads ``2.2e4`` as a string; a scenario file means the number."""
    f = tmp_path / "s.yaml"
    f.write_text(f"{json.dumps(BASE)}\n")  # JSON is YAML
    scn, _ = load_scenario(f, ["plant.parameters.k1=2.2e4"])
    assert scn.plant.parameters["k1"] == 22000.0
    f.write_text(
        "plant: {parameters: {k1: 2.2e4, k2: 1e4}}\n"
        + "\n".join(f"{k}: {json.dumps(v)}" for k, v in BASE.items() if k != "plant")
    )
    scn, _ = load_scenario(f)
    assert scn.plant.parameters == {"k1": 22000.0, "k2": 10000.0}


def test_r_scale_with_interval_updates_is_refused_when_read():
    """Refused as the file is read (so a sweep refuses it before its first run), not when a filter is built."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "scenarios" / "mpc_ukf_switched_12bit.yaml"
    with pytest.raises(InputError, match=r"controller\.estimator\.ukf\.r_scale.*applies to measurement: point"):
        load_scenario(path, {"controller.estimator.ukf.r_scale": 2.0})


@pytest.mark.parametrize(
    "amps, why",
    [
        ([[1, 2], [2]], "motor 2 is on two amplifiers"),
        ([[1]], "motor 2 is on no amplifier"),
        ([[1, 2, 3]], "motor 3 does not exist"),
        ([[1], []], "every amplifier needs at least one motor"),
    ],
)
def test_a_wiring_that_is_not_a_partition_is_one_line(amps, why, tmp_path, capsys):
    from cosim.cli import main

    msg = err(apply_overrides(BASE, {"controller.amplifiers": amps}), why)
    assert "controller.amplifiers" in msg and "is not a partition of the plant's motors 1..2" in msg
    f = tmp_path / "bad.yaml"
    f.write_text(json.dumps(apply_overrides(BASE, {"controller.amplifiers": amps})))
    assert main(["validate", str(f)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.count("\n") == 1 and why in out.err and str(f) in out.err


def test_sharing_is_read_into_amplifiers_and_resolves_the_same():
    """sharing: true is [[1, 2]], false is [[1], [2]]: the same resolved scenario and hash; an override of either
    spelling replaces the other; both at once must agree."""
    for sharing, amps in ((True, [[1, 2]]), (False, [[1], [2]])):
        a = parse_scenario(apply_overrides(BASE, {"controller.sharing": sharing}))
        data = json.loads(json.dumps(BASE))
        del data["controller"]["sharing"]
        b = parse_scenario(apply_overrides(data, {"controller.amplifiers": amps}))
        assert a.controller.amplifiers == amps and a.resolved() == b.resolved()
        assert scenario_hash(a.resolved()) == scenario_hash(b.resolved()) and a.topology.shares == sharing
    data = json.loads(json.dumps(BASE))
    data["controller"]["amplifiers"] = [[1, 2]]
    assert parse_scenario(data).controller.amplifiers == [[1, 2]]  # both, agreeing
    data["controller"]["sharing"] = False
    err(data, r"controller.sharing: sharing: false means amplifiers \[\[1\], \[2\]\], but controller.amplifiers is")
    over = parse_scenario(apply_overrides({**BASE, "controller": {"kind": "lti", "amplifiers": [[1, 2]]}},
                                          {"controller.sharing": False}))  # fmt: skip
    assert over.controller.amplifiers == [[1], [2]]
    assert parse_scenario(apply_overrides(BASE, {"controller.amplifiers": [[2], [1]]})).topology.n_pat == 1
