"""The four-axis SCARA plant FMU: against an independent Lagrangian model, its energy, the lift's sag, FMI."""

import math

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from scipy.linalg import expm
from scipy.optimize import brentq

from cosim.fmu.plant import FmuPlant
from fmu_plant.build import builtin_fmu
from fmu_plant.model.scara4 import SCARA4, STATE_NAMES, Scara4Params, hold_deflection, lifted_mass
from fmu_plant.variables import default_state4
from tests.independent_model4 import Scara4Lagrange

DT = 2e-4
SUB = 1e-5


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def fmu4(request):
    return builtin_fmu(fmi=request.param, model="scara4")


def make(path, parameters=None, x0=None):
    plant = FmuPlant(path, full_state=True, model=SCARA4)
    start = None if x0 is None else dict(zip(STATE_NAMES, map(float, x0), strict=True))
    plant.instantiate(parameters=parameters, start=start)
    return plant


def run(plant, u_of_t, n):
    out = []
    for i in range(n):
        plant.set_inputs(u_of_t(i * DT))
        plant.do_step(i * DT, DT)
        out.append(plant.read().copy())
    return np.array(out)


def u_hold(p):
    return p.screw * lifted_mass(p) * p.g / p.n3 / p.K3



def independent(model, x0, u_of_t, n: int) -> np.ndarray:
    """The independent model's states after each of ``n`` plant steps from ``x0`` (RK4 at the FMU's sub-step)."""
    x, xs = np.array(x0, float), np.empty((n, len(x0)))
    for i in range(n):
        x = model.rk4(x, u_of_t(i * DT), SUB, round(DT / SUB))
        xs[i] = x
    return xs

def test_validates_and_offers_the_four_axis_contract(fmu4):
    assert validate_fmu(str(fmu4)) == []
    md = read_model_description(str(fmu4))
    names = {v.name for v in md.modelVariables}
    assert set(SCARA4.inputs) | set(STATE_NAMES) | set(SCARA4.outputs) <= names
    assert {"m_c", "lead", "eta_s", "F_cz", "n4", "k4", "friction_model", "sub_step"} <= names
    assert md.coSimulation.canGetAndSetFMUstate


def test_start_values_are_the_parameter_table(fmu4):
    """The model description's start values (from Scara4Params) are what the C plant was built with."""
    plant = make(fmu4)
    p = Scara4Params()
    got = plant.get(list(p.names()[:-1]))  # v_s is the models' only (not in the plant)
    assert got == [getattr(p, n) for n in p.names()[:-1]]
    assert np.array_equal(plant.read(), default_state4(p))
    plant.terminate()


def _states(p):
    """Start-up at rest, standstill with the hand turned, and mid-move with every body moving."""
    rest = np.array(default_state4(p))
    turned = rest.copy()
    turned[3], turned[7] = 0.8, p.n4 * 0.8
    moving = rest.copy()
    moving[0] += 0.4
    moving[3] = -0.5
    moving[8:] = [1.5, -2.0, 0.05, 3.0, 1.5 * p.n1, -2.0 * p.n2, 0.05 / p.screw * p.n3, 3.0 * p.n4]
    moving[4] += 0.01  # the transmissions wound up: the springs work too
    moving[7] += 0.2
    return {"rest": rest, "turned": turned, "moving": moving}


@pytest.mark.parametrize("payload", [0.0, 0.3])
@pytest.mark.parametrize("case", ["rest", "turned", "moving"])
def test_the_plant_equals_the_independent_lagrangian_model(case, payload):
    """The C plant (4 x 4 block + the lift, derived by hand) and the Lagrangian of the bodies (sympy, all eight
    coordinates at once) integrate to the same trajectory, RK4 at 10 us on both sides: 1e-9 over 40 ms."""
    p = Scara4Params(M_L=payload)
    x0 = _states(p)[case]
    plant = make(builtin_fmu(model="scara4"), {"friction_model": "none", "M_L": payload}, x0)
    model = Scara4Lagrange(p)
    hold = u_hold(p)

    def u_of_t(t):
        return (0.3 * math.sin(60 * t), -0.2 * math.cos(45 * t), hold + 0.4 * math.sin(80 * t), 0.05)

    n = 200
    xs_c = run(plant, u_of_t, n)
    xs_py = independent(model, x0, u_of_t, n)
    scale = np.maximum(np.abs(xs_py).max(axis=0), 1e-3)
    assert np.max(np.abs(xs_c - xs_py) / scale) < 1e-9
    assert np.ptp(xs_c[:, 2]) > 1e-7 and np.ptp(xs_c[:, 3]) > 1e-5  # the lift and the hand really moved
    plant.terminate()


@pytest.mark.slow
def test_one_second_of_four_axis_motion_equals_the_independent_model():
    """A second of everything at once, friction off: the arm extends and retracts, the lift rises 47 mm, the hand
    turns by 0.95 rad. Every angle and the height agree to 1e-12 (rad, m) absolute, every state to 1e-11 of its
    range (measured: 1.3e-13 rad, 3e-16 m; 2.5e-12 of its range at most, motor 4's rate). 36 s: -m slow."""
    p = Scara4Params()
    x0 = np.array(default_state4(p))
    plant = make(builtin_fmu(model="scara4"), {"friction_model": "none"}, x0)
    model = Scara4Lagrange(p)
    hold = u_hold(p)

    def u_of_t(t):
        s1 = 0.8 * math.sin(2 * math.pi * t)
        return (s1, -s1, hold + 0.02, 0.1 * math.sin(math.pi * t))

    n = 5000
    xs_c = run(plant, u_of_t, n)
    xs_py = independent(model, x0, u_of_t, n)
    err = np.abs(xs_c - xs_py).max(axis=0)
    assert np.all(err[:4] < 1e-12)
    assert np.all(err < 1e-11 * np.ptp(xs_py, axis=0))
    assert np.ptp(xs_c[:, 2]) > 0.04 and np.ptp(xs_c[:, 3]) > 0.9 and np.ptp(xs_c[:, 0]) > 1.0
    plant.terminate()


def test_energy_conserved_without_losses():
    """Damping, viscous and Coulomb friction off and no input: the Lagrangian's energy (kinetic, elastic and
    gravitational, an independent formula) stays constant along the C plant's trajectory."""
    zero = {k: 0.0 for k in ("d1", "d2", "d3", "d4", "bm1", "bm2", "bm3", "bm4")}
    p = Scara4Params(**zero)
    x0 = _states(p)["moving"]
    plant = make(builtin_fmu(model="scara4"), {**zero, "friction_model": "none"}, x0)
    model = Scara4Lagrange(p)
    xs = run(plant, lambda t: (0.0, 0.0, 0.0, 0.0), 1000)  # 0.2 s
    E0 = model.energy(x0)
    E = np.array([model.energy(x) for x in xs])
    kinetic0 = E0 - model.energy(np.concatenate([x0[:8], np.zeros(8)]))
    assert kinetic0 > 1.0
    assert np.max(np.abs(E - E0)) / kinetic0 < 1e-8
    assert np.ptp(xs[:, 2]) > 1e-4  # the carriage fell and bounced on its belt: gravity did work
    plant.terminate()


def test_energy_balance_with_losses():
    """With damping and viscous friction on, the energy's change is the motors' work less what damping took:
    the power integrated along the trajectory matches to 1e-6 of the work done."""
    p = Scara4Params()
    x0 = _states(p)["moving"]
    plant = make(builtin_fmu(model="scara4"), {"friction_model": "none"}, x0)
    model = Scara4Lagrange(p)
    u = np.array([0.5, -0.4, u_hold(p) + 0.3, 0.05])
    xs = np.vstack([x0, run(plant, lambda t: u, 500)])
    E = np.array([model.energy(x) for x in xs])
    q, w = xs[:, :8], xs[:, 8:]
    K = p.K
    motors = (K * u) @ w[:, 4:].T  # the motors' power
    n = p.n
    side = np.column_stack([w[:, 0], w[:, 1], w[:, 2] / p.screw, w[:, 3]])
    twist_rate = w[:, 4:] / n - side
    d = np.array([p.d1, p.d2, p.d3, p.d4])
    bm = np.array([p.bm1, p.bm2, p.bm3, p.bm4])
    loss = (d * twist_rate**2).sum(axis=1) + (bm * w[:, 4:] ** 2).sum(axis=1)
    power = motors - loss
    # Simpson's rule over the 0.2 ms samples (the trajectory is smooth: no friction)
    work = np.concatenate([[0.0], np.cumsum(DT / 3 * (power[:-2:2] + 4 * power[1:-1:2] + power[2::2]))])
    assert np.max(np.abs((E[::2] - E[0]) - work)) < 1e-6 * np.max(np.abs(work))
    assert np.max(np.abs(work)) > 0.05 and q.shape[1] == 8
    plant.terminate()


def _sag(p, times):
    """The carriage's height after the lift's voltage drops from holding to zero, from rest: solved exactly.

    Motor 3 slides at once (the belt pulls it back with far more than its stiction); the carriage stays stuck
    until the belt has unloaded enough that the weight beats its stiction, then both slide down, the screw's
    losses a friction in proportion to the belt's load (a linear system again, while that load is positive).
    The plant checks stick and slip once per 10 us sub-step, so the breakaway is taken at the first sub-step
    boundary after it (as the plant sees it).
    """
    P = p.screw
    mz = lifted_mass(p)
    meff = mz + p.J_s / P**2
    # state s = [z, theta_m3, dz, dtheta_m3, 1]; tau3 = k3 (tm/n3 - z/P) + d3 (dtm/n3 - dz/P)
    tau = np.array([-p.k3 / P, p.k3 / p.n3, -p.d3 / P, p.d3 / p.n3, 0.0])
    # phase 1: carriage stuck, motor sliding down (its friction +F_c3 against the negative rate)
    A1 = np.zeros((5, 5))
    A1[1, 3] = 1.0
    A1[3] = (-tau / p.n3 - p.bm3 * np.eye(5)[3] + p.F_c3 * np.eye(5)[4]) / p.Jm3
    # phase 2: both sliding down; the carriage's friction +(F_cz + (1 - eta_s) tau3 / P) against the fall
    A2 = A1.copy()
    A2[0, 2] = 1.0
    A2[2] = ((1.0 + (1.0 - p.eta_s)) * tau / P - mz * p.g * np.eye(5)[4] + p.F_cz * np.eye(5)[4]) / meff
    s0 = np.array([0.0, p.n3 * hold_deflection(p), 0.0, 0.0, 1.0])

    def margin(t):  # the weight's pull beyond what stiction holds, with the carriage stuck
        s = expm(A1 * t) @ s0
        load = tau @ s / P
        return abs(load - mz * p.g) - p.stiction_ratio * (p.F_cz + (1.0 - p.eta_s) * abs(load))

    t_b = brentq(margin, 1e-9, 0.05)
    t_b = math.ceil(t_b / SUB) * SUB  # the plant's next check
    sb = expm(A1 * t_b) @ s0
    return t_b, np.array([(expm(A1 * t) @ s0 if t <= t_b else expm(A2 * (t - t_b)) @ sb)[0] for t in times])


@pytest.mark.parametrize("payload", [0.0, 0.15, 0.3])
def test_the_lift_sags_as_solved_exactly(payload):
    """Drop the lift's voltage at rest: the carriage holds, breaks away, falls; at 1, 2, 5 and 10 ms its height
    is the exact solution's to 0.2 % of the sag (the plant freezes the screw's friction level over each
    sub-step; the exact solution lets it vary)."""
    p = Scara4Params(M_L=payload)
    plant = make(builtin_fmu(model="scara4"), {"M_L": payload}, default_state4(p))
    plant.set_inputs((0.0, 0.0, 0.0, 0.0))
    times = [1e-3, 2e-3, 5e-3, 10e-3]
    got, t = [], 0.0
    for h in np.diff([0.0, *times]):
        plant.do_step(t, h)
        t += h
        got.append(plant.read()[2])
    t_b, want = _sag(p, times)
    assert 0.0 < t_b < 1e-3  # it broke away within the first millisecond
    assert np.all(np.asarray(got) < 0.0)
    np.testing.assert_allclose(got, want, rtol=2e-3)
    plant.terminate()


def test_the_holding_voltage_holds_and_stiction_holds_the_arm():
    """At rest with the holding voltage the carriage stays exactly where it is, with or without stiction."""
    p = Scara4Params()
    for friction in ("karnopp", "none"):
        plant = make(builtin_fmu(model="scara4"), {"friction_model": friction}, default_state4(p))
        xs = run(plant, lambda t: (0.0, 0.0, u_hold(p), 0.0), 500)
        assert np.max(np.abs(xs[:, 2])) < 1e-12, friction
        plant.terminate()


def test_a_wrist_torque_turns_the_hand_and_the_arm_reacts():
    """Motor 4 rides on the housing: its torque turns the hand one way and the arm the other (the reaction on the
    housing). Turning the arm and motors 1, 2 together (by n1, n2) changes no energy, so with those motors
    unpowered and free of friction the momentum of that motion stays what it was: zero."""
    free = {"bm1": 0.0, "bm2": 0.0}
    p = Scara4Params(**free)
    plant = make(builtin_fmu(model="scara4"), {"friction_model": "none", **free}, default_state4(p))
    xs = run(plant, lambda t: (0.0, 0.0, u_hold(p), 2.0), 100)
    model = Scara4Lagrange(p)
    x = xs[-1]
    assert x[3] > 1e-3  # the hand turned
    assert x[8] + x[9] < -1e-3  # and the arm turned back
    spin = np.array([1.0, 1.0, 0.0, 0.0, p.n1, p.n2, 0.0, 0.0])
    momenta = [spin @ model.mass_matrix(x) @ x[8:] for x in xs]
    hand = abs(model.mass_matrix(x)[3] @ x[8:])
    assert np.max(np.abs(momenta)) < 1e-9 * hand
    plant.terminate()
