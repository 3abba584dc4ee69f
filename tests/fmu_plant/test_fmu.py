"""The C plant through its FMI 2.0 interface."""

import math

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from controller.model import ScaraModel, ScaraParams
from cosim.fmu.plant import FmuPlant, PlantError
from tests import independent_model as ind

DT = 2e-4


def run(plant, u_of_t, n_steps, t0=0.0):
    out = []
    for i in range(n_steps):
        t = t0 + i * DT
        plant.set_inputs(u_of_t(t))
        plant.do_step(t, DT)
        out.append(plant.read().copy())
    return np.array(out)


def make(fmu_path, parameters=None, start=None, name="plant"):
    p = FmuPlant(fmu_path, full_state=True, instance_name=name)
    p.instantiate(parameters=parameters, start=start)
    return p


def test_validates_and_exports_every_function(fmu_path):
    assert validate_fmu(str(fmu_path)) == []
    md = read_model_description(str(fmu_path))
    assert md.coSimulation.canGetAndSetFMUstate
    names = {v.name for v in md.modelVariables}
    for required in (
        "u1",
        "u2",
        "theta1",
        "theta_m2",
        "dtheta_m2",
        "x_load",
        "y_load",
        "L",
        "m_e",
        "M_L",
        "F_c1",
        "K1",
        "u_M",
        "friction_model",
        "sub_step",
    ):
        assert required in names


def test_start_values_equal_c_defaults(fmu_path):
    """The model description (from ScaraParams) and scara.c's defaults must agree."""
    md = read_model_description(str(fmu_path))
    p = make(fmu_path)
    reals = [v for v in md.modelVariables if v.type == "Real" and v.start is not None]
    values = p.get([v.name for v in reals])
    for v, got in zip(reals, values, strict=True):
        assert got == pytest.approx(float(v.start), rel=1e-15, abs=0), v.name
        if v.causality == "parameter":
            assert float(v.start) == getattr(ScaraParams(), v.name, float(v.start))
    p.terminate()


def test_energy_conserved_without_damping_and_friction(fmu_path):
    zero = {"d1": 0.0, "d2": 0.0, "bm1": 0.0, "bm2": 0.0, "friction_model": "none"}
    model = ScaraModel(ScaraParams().replace(**{k: v for k, v in zero.items() if k != "friction_model"}), "none")
    x0 = model.rest_state(math.pi + 0.6, math.pi - 0.6)
    x0[2] += 0.5  # wind up transmission 1 and spin motor 2: energy in every part
    x0[7] = 20.0
    plant = make(
        fmu_path,
        zero,
        dict(zip(("theta_m1", "dtheta_m2"), (x0[2], x0[7]), strict=True))
        | {"theta1": x0[0], "theta2": x0[1], "theta_m2": x0[3]},
    )
    E0 = model.energy(plant.read())
    xs = run(plant, lambda t: (0.0, 0.0), 5000)  # 1 s
    E = model.energy(xs)
    assert E0 > 1e-3
    assert np.max(np.abs(E - E0)) / E0 < 1e-8
    # and something did move: a frozen plant conserves energy too
    assert np.ptp(xs[:, 0]) > 1e-3
    plant.terminate()


def test_c_plant_equals_the_independent_model(fmu_path):
    """The equations written again in numpy (tests/independent_model.py): C RK4 in the FMU and numpy RK4 at 10 us
    agree to 1e-9 rad over 0.5 s."""
    model = ind.ScaraModel(ScaraParams(), "none")
    plant = make(fmu_path, {"friction_model": "none"})
    x = plant.read().copy()

    def u_of_t(t):
        return 0.4 * math.sin(2 * math.pi * 3 * t), -0.3 * math.cos(2 * math.pi * 2 * t)

    n = 2500
    xs_c = run(plant, u_of_t, n)
    xs_py = np.empty_like(xs_c)
    for i in range(n):
        x = model.rk4(x, np.array(u_of_t(i * DT)), 1e-5, 20)
        xs_py[i] = x
    assert np.max(np.abs(xs_c[:, :4] - xs_py[:, :4])) < 1e-9
    assert np.ptp(xs_c[:, 2]) > 1.0  # the motors really moved
    plant.terminate()


def test_stiction_holds_below_breakaway_and_releases_above(fmu_path):
    p = ScaraParams()
    F_s = p.stiction_ratio * p.F_c1
    below = make(fmu_path, name="below")
    x0 = below.read().copy()
    xs = run(below, lambda t: (0.95 * F_s / p.K1, 0.0), 1000)
    assert np.all(xs[:, 2] == x0[2]) and np.all(xs[:, 6] == 0.0)  # exactly at rest
    below.terminate()

    above = make(fmu_path, name="above")
    xs = run(above, lambda t: (1.05 * F_s / p.K1, 0.0), 1000)
    assert xs[-1, 6] > 0.0 and xs[-1, 2] > x0[2]
    # released: it decelerates and sticks again, exactly
    xs2 = run(above, lambda t: (0.0, 0.0), 2000, t0=0.2)
    assert xs2[-1, 6] == 0.0 and xs2[-1, 2] == xs2[-2, 2]
    above.terminate()


def test_instances_do_not_interfere(fmu_path):
    a = make(fmu_path, name="a")
    alone = run(a, lambda t: (0.5, 0.0), 300)
    a.terminate()
    a, b = make(fmu_path, name="a"), make(fmu_path, name="b")
    both = []
    for i in range(300):
        t = i * DT
        a.set_inputs((0.5, 0.0))
        b.set_inputs((-1.0, 2.0))
        b.do_step(t, DT)
        a.do_step(t, DT)
        both.append(a.read().copy())
    assert np.array_equal(np.array(both), alone)
    assert not np.array_equal(b.read(), a.read())
    a.terminate()
    b.terminate()


@pytest.mark.parametrize("fmi", [2, 3])
def test_get_set_state_rewinds_exactly(fmu_path, fmi):
    from fmu_plant.build import build_fmu

    p = make(fmu_path if fmi == 2 else build_fmu(fmi=3))
    run(p, lambda t: (0.8, -0.4), 100)
    s = p.get_state()
    first = run(p, lambda t: (0.3, 0.6), 200, t0=100 * DT)
    p.set_state(s)
    again = run(p, lambda t: (0.3, 0.6), 200, t0=100 * DT)
    assert np.array_equal(first, again)
    p.free_state(s)
    p.terminate()


@pytest.mark.parametrize("h", [1.5e-5, -2e-4, float("nan")])
def test_bad_steps_return_error(fmu_path, h):
    p = make(fmu_path)
    with pytest.raises(PlantError, match="fmi2DoStep"):
        p.do_step(0.0, h)
    assert any("[Error] doStep" in line for line in p.log_lines)
    p.terminate()


def test_inexact_substep_ratio_tolerated(fmu_path):
    """2e-4 / 1e-6 is 200.00000000000003 in floating point: still 200 whole sub-steps,
    and the result equals 0.2 ms taken as 200 explicit 1 us steps."""
    assert 2e-4 / 1e-6 != 200.0
    a = make(fmu_path, {"sub_step": 1e-6}, name="a")
    b = make(fmu_path, {"sub_step": 1e-6}, name="b")
    a.set_inputs((0.5, 0.1))
    b.set_inputs((0.5, 0.1))
    a.do_step(0.0, 2e-4)
    for i in range(200):
        b.do_step(i * 1e-6, 1e-6)
    assert np.array_equal(a.read(), b.read())
    a.terminate()
    b.terminate()


def test_non_finite_input_and_late_parameter_are_errors(fmu_path):
    p = make(fmu_path)
    with pytest.raises(PlantError, match="setting u1=nan"):
        p.set_inputs((float("nan"), 0.0))
    assert any("non-finite" in line for line in p.log_lines)
    with pytest.raises(FMICallException):
        p._fmu.setReal([p.by_name["k1"].valueReference], [1.0])  # parameter after initialisation
    assert any("not a settable" in line for line in p.log_lines)
    p.terminate()


def test_saturation_applied_and_reported_once(fmu_path):
    sat, ref = make(fmu_path, name="sat"), make(fmu_path, name="ref")
    xs_sat = run(sat, lambda t: (25.0, -13.0), 50)
    xs_ref = run(ref, lambda t: (10.0, -10.0), 50)
    assert np.array_equal(xs_sat, xs_ref)
    assert sum("saturated" in line for line in sat.log_lines) == 1
    sat.terminate()
    ref.terminate()


def test_invalid_parameter_refused_at_initialisation(fmu_path):
    p = FmuPlant(fmu_path)
    with pytest.raises(PlantError, match="invalid parameters: Jm1"):
        p.instantiate(parameters={"Jm1": -1.0})
    p.terminate()


def test_a_misbehaving_log_message_cannot_break_the_run(fmu_path):
    """Invalid UTF-8, NULL messages and odd status codes from an FMU's logger are contained."""
    p = make(fmu_path)
    p._logger(None, b"x", 3, b"cat", b"\xff\xfe not utf-8")
    p._logger(None, None, 99, None, None)
    p._logger3(None, 1, b"cat", b"fine")
    p.do_step(0.0, DT)  # still stepping
    assert p.log_lines[0].startswith("[Error]") and p.log_lines[1].startswith("[99]")
    p.terminate()


def test_the_amplifiers_current_loop_is_a_first_order_lag(fmu_path):
    """tau_amp > 0: a motor's torque follows its command through a first-order lag. A pulse of one plant step
    on motor 1 at rest (0 V before: the lag starts at the first command, so a run has no transient at t = 0),
    friction off: at the pulse's end the motor has the fraction (T - tau (1 - e^(-T/tau))) / T of the ideal
    amplifier's speed; some tau later the decaying current has delivered the rest (the lag keeps the impulse),
    so the speeds agree again. State save and restore carry the lag."""
    tau = 80e-6
    pulse = lambda t: (1.0, 0.0) if DT / 2 < t < 1.5 * DT else (0.0, 0.0)  # noqa: E731
    ideal = make(fmu_path, parameters={"friction_model": 0}, name="ideal")
    lagged = make(fmu_path, parameters={"friction_model": 0, "tau_amp": tau}, name="lagged")
    a, b = run(ideal, pulse, 9), run(lagged, pulse, 9)
    assert a[0, 6] == b[0, 6] == 0.0
    want = (DT - tau * (1 - math.exp(-DT / tau))) / DT
    assert b[1, 6] / a[1, 6] == pytest.approx(want, rel=2e-3)
    assert b[-1, 6] / a[-1, 6] == pytest.approx(1.0, abs=2e-2)  # 1.6 ms later: the impulse delivered
    assert b[-1, 7] != 0.0 and a[-1, 7] != 0.0  # motor 2 feels the arm through its transmission either way
    # a rewind replays the lag exactly: the state holds the currents
    s = lagged.get_state()
    again = run(lagged, lambda t: (0.5, 0.0), 3, t0=8 * DT)
    lagged.set_state(s)
    assert np.array_equal(run(lagged, lambda t: (0.5, 0.0), 3, t0=8 * DT), again)
    ideal.terminate()
    lagged.terminate()


def test_an_ideal_amplifier_is_the_plant_without_the_lag(fmu_path):
    """tau_amp = 0 (the default) is bit for bit the plant without a current loop: the command itself."""
    u = lambda t: (0.3 * math.sin(40 * t), -0.2)  # noqa: E731
    a = run(make(fmu_path, name="default"), u, 200)
    b = run(make(fmu_path, parameters={"tau_amp": 0.0}, name="zero"), u, 200)
    assert np.array_equal(a, b)
    with pytest.raises(PlantError, match="tau_amp"):
        make(fmu_path, parameters={"tau_amp": 2.0}, name="slow")
