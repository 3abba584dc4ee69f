"""The breakaway experiment (identify.breakaway): each motor's stiction bracketed from torque ramps at standstill."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.commissioning.breakaway import analyse, phases_for, run_breakaway
from cosim.runner import nominal_params

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
BASE = SCENARIOS / "mpc_ukf_switched_12bit.yaml"

# plants the experiment was not designed on: nominal friction, heavy and unequal friction with a full gripper,
# a higher stiction ratio at 16 bits, almost no stiction beyond Coulomb with an empty gripper; offsets inside the code
PLANTS = [
    ({"F_c1": 0.003, "F_c2": 0.003}, 12, 0.0),
    ({"F_c1": 0.028, "F_c2": 0.008, "M_L": 0.3, "k1": 18500.0}, 12, 7.1e-4),
    ({"F_c1": 0.010, "F_c2": 0.015, "stiction_ratio": 1.5, "k2": 13000.0}, 16, 3.3e-5),
    ({"F_c1": 0.005, "F_c2": 0.020, "stiction_ratio": 1.05, "M_L": 0.0}, 12, 1.3e-3),
]


def _scenario(plant: dict, bits: int, zero: float):
    sets = {f"plant.parameters.{k}": v for k, v in plant.items()}
    return cosim.load_scenario(BASE, set={**sets, "sensors.encoder_bits": bits, "sensors.zero_offset_rad": zero})


def _start_state(scn):
    from cosim.commissioning.experiments import experiment_scenario
    from cosim.runner import controller_for
    from cosim.scenario_identify import ExperimentCfg, OffsetPoint

    hold = experiment_scenario(scn, ExperimentCfg(name="hold", duration=0.1, points=[OffsetPoint(t=0.0)]))
    return controller_for(hold).reference.x_star[0].copy()


@pytest.fixture(scope="module", params=range(len(PLANTS)), ids=["nominal", "heavy", "ratio1.5_16bit", "ratio1.05"])
def ramps(request):
    plant, bits, zero = PLANTS[request.param]
    scn = _scenario(plant, bits, zero)
    data = run_breakaway(scn, SCENARIOS, "test")
    true = nominal_params(scn, "test").replace(**plant)
    return scn, data, true, analyse(scn, data, true, _start_state(scn), 20)


def test_the_bracket_holds_each_motors_stiction(ramps):
    """On the plant's own parameters the bracket holds the true F_s = ratio F_c, and is tight (10 %),
    its middle within 1.5 %."""
    scn, data, true, r = ramps
    assert data.error is None and not r.notes
    for m, F_c in enumerate((true.F_c1, true.F_c2)):
        F_s = true.stiction_ratio * F_c
        lo, hi = r.interval[m]
        assert lo <= F_s <= hi, (m, lo, F_s, hi)
        # the width is the ramp's rise while the motor moves one code after breaking loose: 0.2-3 % here, 7 %
        # where stiction barely exceeds Coulomb friction (little torque to spare, a slow first code)
        assert hi - lo <= 0.10 * F_s, (m, lo, hi)
        assert abs(r.F_s[m] / F_s - 1) <= 0.015
    lo, hi = r.ratio_interval
    assert lo <= true.stiction_ratio <= hi and hi - lo <= 0.10 * true.stiction_ratio


def test_the_ramps_stop_at_the_first_code_and_serve_one_motor(ramps):
    """Each ramp drives one motor and is 0 V from the sample its code moved; the others get exactly 0 V,
    as a shared amplifier needs; no motor wanders (a few codes at most over the experiment)."""
    scn, data, true, r = ramps
    phases, n = phases_for(scn)
    assert len(data.y) == n + 1
    q = scn.sensors.resolution
    for ph in phases:
        u = data.u[ph.i0 : ph.i1]
        others = [i for i in range(data.u.shape[1]) if i != ph.motor]
        assert np.all(u[:, others] == 0.0)
        moved = np.flatnonzero(np.abs(data.y[ph.i0 : ph.i1, ph.motor] - data.y[ph.i0, ph.motor]) >= 0.5 * q)
        assert len(moved), ph
        assert np.all(u[moved[0] :, ph.motor] == 0.0) and np.all(np.sign(u[: moved[0], ph.motor]) == ph.sign)
    assert np.max(np.abs(data.y - data.y[0])) <= 4 * q


def test_a_motor_stiction_cannot_move_is_said():
    """A ceiling below the stiction: no bracket, the reason named, and identification would call it poor."""
    plant = {"F_c1": 0.03, "F_c2": 0.003}
    scn = _scenario(plant, 12, 0.0)
    scn = cosim.load_scenario(BASE, set={**{f"plant.parameters.{k}": v for k, v in plant.items()},
                                         "identify.breakaway.u_max_V": 0.1})  # fmt: skip
    data = run_breakaway(scn, SCENARIOS, "test")
    true = nominal_params(scn, "test").replace(**plant)
    r = analyse(scn, data, true, _start_state(scn), 20)
    assert np.isnan(r.F_s[0]) and r.interval[1][0] <= 1.2 * 0.003 <= r.interval[1][1]
    assert any("motor 1 did not break away below 0.1 V" in n for n in r.notes)


def test_identification_brackets_a_stiction_the_model_was_not_told():
    """End to end, on the identified model (not the plant's own parameters): a plant whose stiction ratio is 1.45,
    friction and payload off nominal; identified.yaml's ratio is the plant's to 2 %, inside its bracket."""
    plant = {"F_c1": 0.012, "F_c2": 0.0065, "M_L": 0.22, "k1": 19300.0, "stiction_ratio": 1.45}
    sets = {f"plant.parameters.{k}": v for k, v in plant.items()}
    ident = cosim.identify(BASE, set={**sets, "sensors.zero_offset_rad": 4.4e-4})
    assert ident.exit_code == 0, ident.poor
    lo, hi = ident.breakaway.ratio_interval
    assert lo <= 1.45 <= hi and ident.parameters["stiction_ratio"] == pytest.approx(1.45, rel=0.02)
    for m, F_c in enumerate((plant["F_c1"], plant["F_c2"])):
        blo, bhi = ident.breakaway.interval[m]
        assert blo <= 1.45 * F_c <= bhi, (m, blo, bhi)
    assert ident.overlay()["controller"]["model"]["parameters"]["stiction_ratio"] == pytest.approx(1.45, rel=0.02)
