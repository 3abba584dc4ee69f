"""The single-amplifier MPC: backends agree, commands are exact, the velocity form is offset-free."""

import math

import numpy as np
import pytest

from controller.backends import CvxpyEnumBackend, CvxpyMiqpBackend, FastBackend
from controller.base import Measurement
from controller.model import ScaraModel, ScaraParams
from controller.mpc import MpcController
from controller.mpc_data import C_MOTOR, MpcData, MpcOptions
from controller.reference import Pose, Trajectory, build_reference
from controller.topology import Topology

TWO = Topology(((1, 2),), 2)


def switching_set(N, Ns):
    return TWO.switching_set(N, Ns)

TS = 1e-3


def reference(params, n=700):
    return build_reference(Trajectory.extend_retract(math.radians(70), 0.0), params, TS, n)


def instances(data, rng, count, scale):
    """Random (k, f, const, c, u_prev) around the reference: deviations of the size seen in closed loop."""
    out = []
    for _ in range(count):
        k = int(rng.integers(1, data.H.shape[0]))
        xt = rng.normal(0, scale, 8) * np.array([1e-5, 1e-5, 1e-3, 1e-3, 1e-3, 1e-3, 1e-1, 1e-1])
        xt_prev = xt + rng.normal(0, scale, 8) * np.array([1e-6, 1e-6, 1e-4, 1e-4, 1e-4, 1e-4, 1e-2, 1e-2])
        u_prev = rng.normal(0, 0.05 * scale, 2)
        e = C_MOTOR @ xt
        v = np.concatenate([xt - xt_prev, xt_prev, u_prev, e])
        c, f, const = data.linear_term(k, v, u_prev, e)
        out.append((k, f, const, c, u_prev))
    return out


def agree(a, b):
    assert a.status == 0 and b.status == 0
    assert b.seq_index == a.seq_index
    assert abs(b.cost - a.cost) <= max(1e-6 * abs(a.cost), 1e-12)


@pytest.fixture(scope="module", params=[(10.0, 1.0), (1.5, 40.0)], ids=["nominal", "tight_bounds"])
def setup(request):
    u_max, scale = request.param
    params = ScaraParams(u_m=-u_max, u_M=u_max)
    data = MpcData(reference(params), params, MpcOptions(N=10, Ns=3), 600)
    return data, instances(data, np.random.default_rng(0), 12, scale), u_max


def test_fast_equals_cvxpy_enumeration(setup):
    data, inst, u_max = setup
    fast, ref = FastBackend(data), CvxpyEnumBackend(data, "CLARABEL")
    seqs = switching_set(10, 3)
    active = 0
    for k, f, const, c, up in inst:
        a = fast.solve(k, f, const, c, up, seqs, 0)
        agree(a, ref.solve(k, f, const, c, up, seqs, 0))
        active += np.sum(np.isclose(a.z, data.lb[k]) | np.isclose(a.z, data.ub[k]))
    if u_max < 2:
        assert active > 0  # the tight case really exercises the voltage bounds


def test_fast_equals_the_miqp_through_cvxpy(setup):
    data, inst, _ = setup
    fast, miqp = FastBackend(data), CvxpyMiqpBackend(data, "SCIP")
    seqs = switching_set(10, 3)
    for k, f, const, c, up in inst[:3]:
        agree(fast.solve(k, f, const, c, up, seqs, 0), miqp.solve(k, f, const, c, up, seqs, 0))


def test_full_set_equals_brute_force():
    params = ScaraParams()
    data = MpcData(reference(params), params, MpcOptions(N=6, Ns=6), 600)
    fast, ref = FastBackend(data), CvxpyEnumBackend(data, "CLARABEL")
    seqs = switching_set(6, 6)
    for k, f, const, c, up in instances(data, np.random.default_rng(5), 3, 1.0):
        agree(fast.solve(k, f, const, c, up, seqs, 0), ref.solve(k, f, const, c, up, seqs, 0))


def test_ties_go_to_the_first_sequence():
    params = ScaraParams()
    data = MpcData(reference(params), params, MpcOptions(N=10, Ns=3), 600)
    seqs = switching_set(10, 3)
    # identical rows tie exactly: whichever of them is optimal, the first copy must win
    dup = np.vstack([seqs[3], seqs[3], seqs[5], seqs[5]])
    k, f, const, c, up = instances(data, np.random.default_rng(1), 1, 1.0)[0]
    for b in (FastBackend(data), CvxpyEnumBackend(data, "CLARABEL")):
        assert b.solve(k, f, const, c, up, dup, 0).seq_index in (0, 2)


@pytest.fixture(scope="module")
def standstill():
    pose = (math.pi + math.radians(70), math.pi - math.radians(70))
    params = ScaraParams()
    ref = build_reference(Trajectory([Pose(0.0, *pose)]), params, TS, 400)
    return params, ref


def closed_loop(params, ref, form, disturbance, steps=300, sharing=True):
    """The nominal numpy model as plant, with a constant disturbance torque on the motors."""
    opts = MpcOptions(N=10, Ns=3, form=form, topology=Topology.from_sharing(sharing))
    ctrl = MpcController(ref, params, opts, steps)
    plant = ScaraModel(params, "none")
    x = ref.x_star[0].copy()
    us = []
    for j in range(steps):
        cmd = ctrl.step(j, Measurement(j * TS, x[2:4], x_true=x.copy()))
        us.append((cmd.u.copy(), cmd.pattern, cmd.info["status"]))
        x = plant.rk4(x, cmd.u, 2e-4, 5, disturbance=np.asarray(disturbance))
    return x - ref.x_star[0], us


def test_velocity_form_removes_a_constant_disturbance_and_standard_does_not(standstill):
    params, ref = standstill
    dist = np.array([0.004, -0.003])  # N m on the motors, never told to the controller
    err_v, us_v = closed_loop(params, ref, "velocity", dist)
    err_s, _ = closed_loop(params, ref, "standard", dist)
    assert np.abs(err_v[2:4]).max() < 1e-6  # motor angle offset [rad]
    assert np.abs(err_s[2:4]).max() > 1e-4
    for u, pattern, status in us_v:
        assert u[0] * u[1] == 0.0 and pattern in (0, 1) and status == 0
        assert u[1 - pattern] == 0.0  # pattern 0 serves motor 1: u2 is exactly zero


def test_commands_within_the_amplifier_limits_when_tight(standstill):
    _, ref = standstill
    params = ScaraParams(u_m=-0.02, u_M=0.02)
    _, us = closed_loop(params, ref, "velocity", np.array([0.004, -0.003]), steps=100)
    assert max(abs(u).max() for u, _, _ in us) <= 0.02
    assert any(abs(u).max() == 0.02 for u, _, _ in us)  # the limit was reached


def test_no_sharing_uses_both_inputs(standstill):
    params, ref = standstill
    err, us = closed_loop(params, ref, "velocity", np.array([0.004, -0.003]), sharing=False)
    assert any(u[0] != 0 and u[1] != 0 for u, _, _ in us) and all(p == 0 for _, p, _ in us)  # the one pattern
    assert np.abs(err[2:4]).max() < 1e-6


def test_options_validated_when_built():
    with pytest.raises(ValueError, match="Ns"):
        MpcOptions(N=4, Ns=5)
    with pytest.raises(ValueError, match="backend"):
        MpcOptions(backend="magic")
    with pytest.raises(ValueError, match="R"):
        MpcOptions(R=(0.0, 1.0))


@pytest.mark.parametrize("compiled", [True, False])
def test_solver_failure_falls_back_and_is_recorded(standstill, compiled):
    params, ref = standstill
    ctrl = MpcController(ref, params, MpcOptions(N=10, Ns=3), 50, compiled=compiled)
    x = ref.x_star[0].copy()
    x[2] += 1e-3
    ok = ctrl.step(0, Measurement(0.0, x[2:4], x_true=x))
    assert ok.info["status"] == 0 and not ok.info["fallback"]

    def broken(*args):
        raise RuntimeError("solver crashed")

    if compiled:
        ctrl.compiled.inject_failures(10**6)
    else:
        ctrl.backend.solve = broken
    shifted = ctrl.step(1, Measurement(1e-3, x[2:4], x_true=x))
    assert shifted.info["fallback"] and shifted.info["status"] == 1  # previous plan shifted
    assert shifted.info["solver_status"] == 3
    assert shifted.u[1 - shifted.pattern] == 0.0 and np.all(np.abs(shifted.u) <= params.u_M)
    served = shifted.pattern
    assert shifted.u[served] == pytest.approx(ref.u_star[1][served] + ctrl.plan[served], abs=1e-15)
    ctrl.reset()
    first = ctrl.step(0, Measurement(0.0, x[2:4], x_true=x))
    assert first.info["status"] == 2 and first.u[1 - first.pattern] == 0.0  # no plan yet: feed-forward candidate


@pytest.mark.parametrize(
    "opts",
    [
        MpcOptions(N=10, Ns=3, Q_arm=(50.0, 50.0)),
        MpcOptions(N=10, Ns=10),
        MpcOptions(N=6, Ns=2, form="standard"),
        MpcOptions(N=8, Ns=3, topology=Topology.from_sharing(False)),
        MpcOptions(N=10, Ns=1, quiet_after_s=0.02),
        MpcOptions(N=10, Ns=3, dither_V=(0.25, 0.1)),
        MpcOptions(N=10, Ns=1, quiet_after_s=0.02, dither_V=0.2),
    ],
    ids=["ns3_arm", "full_bb", "standard", "no_sharing", "quiet", "dither", "quiet_dither"],
)
def test_the_sample_in_c_equals_the_numpy_bookkeeping(opts):
    """The C sample (features, linear term, solve, command, fallbacks, standstill) against the numpy one around
    the same exact solver, in closed loop on the nominal model: the same sequences at every sample, commands
    equal to round-off (the linear term's sums run in another order than BLAS's)."""
    params = ScaraParams(u_m=-1.5, u_M=1.5)  # the voltage bound active during the move
    er = Trajectory.extend_retract(math.radians(70), 0.0).poses
    traj = Trajectory([Pose(0.0, er[0].theta1, er[0].theta2), Pose(0.4, er[1].theta1, er[1].theta2)])  # then still
    ref = build_reference(traj, params, TS, 800)
    n = 700
    plant = ScaraModel(params, "none")
    runs = []
    for compiled in (True, False):
        ctrl = MpcController(ref, params, opts, n, compiled=compiled)
        x = ref.x_star[0].copy()
        x[2] += 2e-3  # start off the reference
        us, seqs = [], []
        for j in range(n):
            cmd = ctrl.step(j, Measurement(j * TS, x[2:4], x_true=x))
            us.append(cmd.u)
            seqs.append((cmd.pattern, cmd.info["seq"], cmd.info["status"]))
            x = plant.rk4(x, cmd.u, 2e-4, 5, disturbance=np.array([2e-3, -1e-3]))
        runs.append((np.array(us), seqs))
    (u_c, s_c), (u_p, s_p) = runs
    assert s_c == s_p
    assert np.max(np.abs(u_c - u_p)) <= 1e-9
    if opts.quiet_after_s:
        assert any(s[1] == -1 for s in s_c)  # standstill samples were met


def test_dither_at_standstill_only_on_the_served_motor_and_outside_the_bookkeeping():
    """dither_V: while the reference is still over the horizon, the served motor's command is the MPC's
    +- the amplitude, the sign turning at each service of that motor; during a move, and on the unserved
    motor, nothing changes. The MPC's plan is the undithered one's: the dither stays out of u~_{k-1}."""
    params = ScaraParams()
    traj = Trajectory.extend_retract(math.radians(70), 0.0)  # the first move, then its dwell
    ref = build_reference(traj, params, TS, 3100)
    n, amp = 3000, (0.25, 0.1)
    plain = MpcController(ref, params, MpcOptions(N=10, Ns=3), n)
    dith = MpcController(ref, params, MpcOptions(N=10, Ns=3, dither_V=amp), n)
    still = np.all(ref.dtheta == 0, axis=1) & np.all(ref.ddtheta == 0, axis=1)
    assert dith.still.any() and not dith.still[~still[:n]].any()
    sign = [1.0, 1.0]
    seen = 0
    for j in range(800, 1100):  # the end of the move, then the dwell
        x = ref.x_star[j].copy()
        x[2] += 1e-3 * math.sin(0.05 * j)  # the same state for both: their plans must not see the dither
        meas = Measurement(j * TS, x[2:4], x_true=x)
        a, b = plain.step(j, meas), dith.step(j, meas)
        assert a.pattern == b.pattern and a.info["seq"] == b.info["seq"]
        assert b.u[1 - b.pattern] == 0.0
        m = b.pattern
        want = a.u.copy()
        if dith.still[j]:
            want[m] = min(max(a.u[m] + sign[m] * amp[m], params.u_m), params.u_M)
            sign[m] = -sign[m]
            seen += 1
        assert np.array_equal(b.u, want)
    assert 0 < seen < 300
    with pytest.raises(ValueError, match="dither_V"):
        MpcOptions(dither_V=(0.1,))
    with pytest.raises(ValueError, match="dither_V"):
        MpcOptions(dither_V=-0.1)


def test_branch_and_bound_equals_enumeration_of_all_1024():
    from controller.qp import solve_full, solve_sequences

    params = ScaraParams(u_m=-1.5, u_M=1.5)
    data = MpcData(reference(params), params, MpcOptions(N=10, Ns=10), 600)
    seqs = switching_set(10, 10)
    z1, z2 = np.empty(20), np.empty(20)
    for scale in (1.0, 40.0):  # nominal and with active voltage bounds
        for k, f, const, _c, _up in instances(data, np.random.default_rng(11), 6, scale):
            zfix = -data.u_star_stack[k]
            idx, cost, _, st = solve_sequences(data.H[k], f, const, data.lb[k], data.ub[k], zfix, seqs, TWO, z1)
            for hint in (-1, 5, 1000):  # the warm start must not change the answer
                row, cost_bb, _, _, st_bb = solve_full(data.H[k], f, const, data.lb[k], data.ub[k], zfix, 10, TWO, hint,
                                                       z2)
                assert st == st_bb == 0 and row == idx
                assert abs(cost_bb - cost) <= max(1e-9 * abs(cost), 1e-12)
                assert np.allclose(z1, z2, atol=1e-12)


def test_quiet_at_standstill_commands_the_feed_forward_only():
    """quiet_after_s: once the reference has been still that long (and stays so over the horizon),
    the command is u* with the unserved input at 0 V; during a move the MPC runs as before."""
    params = ScaraParams()
    traj = Trajectory.extend_retract(math.radians(70), 0.0)  # still until the first move starts
    ref = build_reference(traj, params, TS, 3100)
    opts = MpcOptions(N=10, Ns=3, quiet_after_s=0.02)
    ctrl = MpcController(ref, params, opts, 3000)
    still = np.all(ref.dtheta == 0, axis=1) & np.all(ref.ddtheta == 0, axis=1)
    assert ctrl.quiet.any() and not ctrl.quiet[still[:3000] == 0].any()  # never while the reference moves
    first = int(np.argmax(ctrl.quiet))
    assert first >= 20 and still[first - 20 : first + 11].all()  # still for 20 ms and over the horizon
    x = ref.x_star[first].copy()
    cmd = ctrl.step(first, Measurement(first * TS, x[2:4], x_true=x))
    assert cmd.info["n_qp"] == 0 and cmd.u[1 - cmd.pattern] == 0.0
    assert np.allclose(cmd.u[cmd.pattern], ref.u_star[first][cmd.pattern], rtol=0, atol=1e-15)
    plain = MpcController(ref, params, MpcOptions(N=10, Ns=3), 3000)
    assert not plain.quiet.any()
    with pytest.raises(ValueError, match="quiet_after_s"):
        MpcOptions(quiet_after_s=-1.0)


@pytest.mark.parametrize("Q_arm", [(0.0, 0.0), (20.0, 50.0)])
def test_qp_cost_equals_a_direct_simulation_with_arm_weights(Q_arm):
    """``z'Hz + 2f'z + const`` is the cost of (28) on a direct simulation of the LTV deviation system with
    the constant disturbance the two last samples imply, the arm outputs ``n theta`` weighted by ``Q_arm``."""
    params = ScaraParams()
    opts = MpcOptions(N=8, Ns=3, Q_arm=Q_arm)
    data = MpcData(reference(params), params, opts, 600)
    assert data.C.shape == ((4, 8) if Q_arm[0] else (2, 8))
    rng = np.random.default_rng(3)
    Ad, Bd = data.Ad, data.Bd
    scale = np.array([1e-5, 1e-5, 1e-3, 1e-3, 1e-3, 1e-3, 1e-1, 1e-1])
    for k in (1, 250, 520):
        xt_prev, xt = rng.normal(size=8) * scale, rng.normal(size=8) * scale
        u_prev = rng.normal(size=2) * 0.05
        w = xt - Ad[k - 1] @ xt_prev - Bd[k - 1] @ u_prev  # the disturbance implied by the last step
        e = data.C @ xt
        c, f, const = data.linear_term(k, np.concatenate([xt - xt_prev, xt_prev, u_prev, e]), u_prev, e)
        z = rng.normal(size=2 * opts.N) * 0.05
        Qd = np.diag(list(opts.Q) + list(Q_arm)) if Q_arm[0] else np.diag(opts.Q)
        Pd = np.diag(list(opts.P) + list(Q_arm)) if Q_arm[0] else np.diag(opts.P)
        J, x, up = e @ Qd @ e, xt.copy(), u_prev
        for i in range(opts.N):
            u = z[2 * i : 2 * i + 2]
            x = Ad[k + i] @ x + Bd[k + i] @ u + w
            y = data.C @ x
            J += y @ (Pd if i == opts.N - 1 else Qd) @ y + (u - up) @ np.diag(opts.R) @ (u - up)
            up = u
        assert z @ data.H[k] @ z + 2 * f @ z + const == pytest.approx(J, rel=1e-9)
    with pytest.raises(ValueError, match="Q_arm"):
        MpcOptions(Q_arm=(-1.0, 0.0))
