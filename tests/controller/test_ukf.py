"""The UKF: accuracy beyond the encoder, disturbance estimation, agreement with filterpy, a sane covariance."""

import math

import numpy as np
import pandas as pd
import pytest

from controller.base import Measurement
from controller.model import ScaraModel, ScaraParams
from controller.mpc import MpcController
from controller.mpc_data import MpcOptions
from controller.reference import Pose, Trajectory, build_reference
from controller.topology import Topology
from controller.ukf import UkfEstimator, UkfOptions
from cosim.cli import main
from tests import independent_model as ind

SCENARIOS = __import__("pathlib").Path(__file__).resolve().parents[2] / "scenarios"
Q12 = 2 * math.pi / 4096


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A closed-loop MPC + UKF run on the FMU: measurements, commands, true states."""
    out = tmp_path_factory.mktemp("ukf") / "run"
    main(["run", str(SCENARIOS / "mpc_ukf_switched_12bit.yaml"), "--out", str(out), "--quiet", "--set", "duration=1.2"])
    ts = pd.read_parquet(out / "timeseries.parquet").iloc[::5].reset_index(drop=True)
    params = ScaraParams()
    ref = build_reference(Trajectory.extend_retract(math.radians(70), 0.0), params, 1e-3, len(ts) + 20)
    return ts, ref, params


def replay(ts, ref, params, opts, batched=True, check=None):
    est = UkfEstimator(ref, params, opts, batched=batched)
    xs = []
    u_prev = np.zeros(2)
    for j in range(len(ts)):
        y = ts[["y1", "y2"]].iloc[j].to_numpy()
        xs.append(est.update(j, Measurement(j * 1e-3, y), u_prev).copy())
        if check is not None:
            check(est.kf.P)
        u_prev = ts[["u1", "u2"]].iloc[j].to_numpy()
    return np.array(xs), est


def test_arm_angles_far_better_than_the_encoder_alone(recorded):
    ts, ref, params = recorded
    xs, _ = replay(ts, ref, params, UkfOptions(impl="compiled"))
    moving = (ts["t"] > 0.05) & (ts["t"] < 0.85)
    true = ts[["theta1", "theta2"]].to_numpy()[moving]
    est = xs[moving][:, :2]
    naive = ts[["y1", "y2"]].to_numpy()[moving] / params.n  # quantised motor angle through the reduction
    rms_ukf = np.sqrt(np.mean((est - true) ** 2))
    rms_naive = np.sqrt(np.mean((naive - true) ** 2))
    assert rms_ukf < 0.2 * rms_naive


@pytest.mark.parametrize("impl", ["filterpy", "compiled"])
def test_equal_to_plain_filterpy_with_a_per_point_model(recorded, impl):
    ts, ref, params = recorded
    ts = ts.iloc[:400]
    plain, _ = replay(ts, ref, params, UkfOptions(impl="filterpy"), batched=False)
    other, _ = replay(ts, ref, params, UkfOptions(impl=impl), batched=True)
    assert np.max(np.abs(other - plain)) < 1e-9


def test_covariance_stays_symmetric_positive_definite(recorded):
    ts, ref, params = recorded

    def check(P):
        assert np.array_equal(P, P.T)
        assert np.linalg.eigvalsh(P).min() > 0

    replay(ts, ref, params, UkfOptions(impl="compiled"), check=check)


def test_disturbance_states_converge_to_an_injected_torque():
    params = ScaraParams()
    pose = (math.pi + math.radians(70), math.pi - math.radians(70))
    ref = build_reference(Trajectory([Pose(0.0, *pose)]), params, 1e-3, 900)
    q = 2 * math.pi / 2**16
    est = UkfEstimator(ref, params, UkfOptions(resolution_rad=q, disturbance_std=0.01))
    ctrl = MpcController(ref, params, MpcOptions(N=10, Ns=3, topology=Topology.from_sharing(False)), 800, estimator=est)
    plant = ScaraModel(params, "sigmoid")  # the filter's own model: the torque is the only unknown
    injected = np.array([0.006, -0.004])
    x = ref.x_star[0].copy()
    for j in range(800):
        y = q * np.round(x[2:4] / q)
        cmd = ctrl.step(j, Measurement(j * 1e-3, y))
        x = plant.rk4(x, cmd.u, 2e-4, 5, disturbance=injected)
    assert est.disturbance == pytest.approx(injected, rel=0.05)


def test_merwe_weights_equal_filterpys_bit_for_bit():
    from filterpy.kalman import MerweScaledSigmaPoints

    from controller.ukf_fast import MerwePoints

    for alpha, beta, kappa in ((0.5, 2.0, 0.0), (1.0, 2.0, 3.0 - 10), (0.1, 0.0, 1.0)):
        a, b = MerweScaledSigmaPoints(10, alpha, beta, kappa), MerwePoints(10, alpha, beta, kappa)
        assert np.array_equal(a.Wm, b.Wm) and np.array_equal(a.Wc, b.Wc)


def test_the_compiled_path_does_not_import_filterpy():
    """filterpy imports scipy.stats (about 1 s); a compiled-path run must not pay for it."""
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "from controller.model import ScaraParams\n"
        "from controller.reference import Trajectory, build_reference\n"
        "from controller.ukf import UkfEstimator, UkfOptions\n"
        "p = ScaraParams(); ref = build_reference(Trajectory.extend_retract(1.2, 0.0), p, 1e-3, 50)\n"
        "UkfEstimator(ref, p, UkfOptions())\n"
        "print('filterpy' in sys.modules, 'scipy.signal' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def replay_encoder_rate(ts_fine, ref, ref_fine, params, opts, batched=True, q=Q12):
    """Replay a plant-rate recording with every encoder sample latched, as the master hands them over."""
    est = UkfEstimator(ref, params, opts, batched=batched, ref_fine=ref_fine)
    th = ts_fine[["theta_m1", "theta_m2"]].to_numpy()
    ys = q * np.round(th / q)
    u = ts_fine[["u1", "u2"]].to_numpy()
    xs, u_prev = [], np.zeros(2)
    for j in range(len(ts_fine) // 5):
        ticks = np.arange(max((j - 1) * 5 + 1, 0), j * 5 + 1)
        meas = Measurement(j * 1e-3, ys[j * 5], None, ticks * 2e-4, ys[ticks])
        xs.append(est.update(j, meas, u_prev).copy())
        u_prev = u[j * 5]
    return np.array(xs), est


def record_fine(tmp_path_factory, duration):
    """A closed-loop run's plant-rate recording, the plant-rate reference and the parameters."""
    out = tmp_path_factory.mktemp("ukf_fine") / "run"
    scn = str(SCENARIOS / "mpc_ukf_switched_12bit.yaml")
    main(["run", scn, "--out", str(out), "--quiet", "--set", f"duration={duration}"])
    ts = pd.read_parquet(out / "timeseries.parquet")
    params = ScaraParams()
    traj = Trajectory.extend_retract(math.radians(70), 0.0)
    return ts, build_reference(traj, params, 2e-4, len(ts) + 100), params


@pytest.fixture(scope="module")
def recorded_fine(tmp_path_factory):
    return record_fine(tmp_path_factory, 0.8)


@pytest.mark.parametrize("impl", ["filterpy", "compiled"])
def test_encoder_rate_updates_equal_plain_filterpy(recorded_fine, impl):
    ts, ref_fine, params = recorded_fine
    ref = ref_fine.every(5)
    opts = UkfOptions(impl="filterpy", update_rate="encoder")
    plain, _ = replay_encoder_rate(ts.iloc[:2500], ref, ref_fine, params, opts, batched=False)
    other, _ = replay_encoder_rate(ts.iloc[:2500], ref, ref_fine, params, UkfOptions(impl=impl, update_rate="encoder"))
    assert np.max(np.abs(other - plain)) < 1e-9


def test_encoder_rate_updates_use_the_samples_between_ticks(recorded_fine):
    """With the samples between controller ticks the motor-angle estimate is closer to the truth."""
    ts, ref_fine, params = recorded_fine
    ref = ref_fine.every(5)
    fast, _ = replay_encoder_rate(ts, ref, ref_fine, params, UkfOptions(update_rate="encoder"))
    slow, _ = replay_encoder_rate(ts, ref, ref_fine, params, UkfOptions())
    true = ts[["theta_m1", "theta_m2"]].to_numpy()[::5][: len(fast)]
    moving = slice(50, 700)
    err = lambda xs: np.sqrt(np.mean((xs[moving, 2:4] - true[moving]) ** 2))  # noqa: E731
    assert err(fast) < 0.9 * err(slow)
    with pytest.raises(ValueError, match="encoder"):
        UkfEstimator(ref, params, UkfOptions(update_rate="encoder"))
    with pytest.raises(ValueError, match="update_rate"):
        UkfOptions(update_rate="sometimes")


def test_the_interval_update_keeps_the_estimate_inside_the_measured_code():
    """Whatever the prior, the measured angle's posterior mean is inside the code; with the prior
    inside the code the estimate stays there and the variance does not grow."""
    from controller.ukf import interval_update_numpy
    from controller.ukf_fast import interval_pair

    rng = np.random.default_rng(11)
    q = Q12
    for _ in range(300):
        A = rng.normal(size=(10, 10))
        P = A @ A.T * (q * rng.uniform(0.01, 3.0)) ** 2 / 10 + 1e-12 * np.eye(10)
        x = rng.normal(size=10) * q
        z = q * np.round(rng.normal(size=2) * 2)  # code centres
        x1, P1 = x.copy(), P.copy()
        interval_pair(x1, P1, z, q)
        x2, P2 = x.copy(), P.copy()
        interval_update_numpy(x2, P2, z, q)
        assert np.max(np.abs(x1 - x2)) < 1e-12 and np.max(np.abs(P1 - P2)) < 1e-15
        assert np.all(np.abs(x1[2:4] - z) <= q / 2 + 1e-15)  # inside the measured codes
        inside = np.abs(x[2:4] - z) <= q / 2
        assert np.all(np.diag(P1)[2:4] <= np.diag(P)[2:4] + 1e-18)
        if inside[0] and np.sqrt(P[2, 2]) < 0.01 * q:  # a sharp prior well inside: (almost) no change
            assert abs(x1[2] - x[2]) < 1e-3 * q


@pytest.mark.parametrize("impl", ["filterpy", "compiled"])
def test_interval_measurement_paths_agree(recorded_fine, impl):
    """Sample by sample from the same state: a whole replay amplifies round-off through the non-smooth
    interval and stick-slip decisions (1e-15 at start-up, 1e-6 rad/s some 40 samples later on one recording),
    which would test the recording, not the implementations."""
    ts, ref_fine, params = recorded_fine
    ref = ref_fine.every(5)
    base = {"update_rate": "encoder", "measurement": "interval"}
    plain = UkfEstimator(ref, params, UkfOptions(impl="filterpy", **base), batched=False, ref_fine=ref_fine)
    other = UkfEstimator(ref, params, UkfOptions(impl=impl, **base), ref_fine=ref_fine)
    th = ts[["theta_m1", "theta_m2"]].to_numpy()[:2500]
    ys, u = Q12 * np.round(th / Q12), ts[["u1", "u2"]].to_numpy()
    u_prev, worst = np.zeros(2), 0.0
    for j in range(len(th) // 5):
        ticks = np.arange(max((j - 1) * 5 + 1, 0), j * 5 + 1)
        meas = Measurement(j * 1e-3, ys[j * 5], None, ticks * 2e-4, ys[ticks])
        if j > 0:  # the same state before the step
            other.kf.x, other.kf.P = plain.kf.x.copy(), plain.kf.P.copy()
        a, b = plain.update(j, meas, u_prev), other.update(j, meas, u_prev)
        worst = max(worst, float(np.max(np.abs(a - b) / (1.0 + np.abs(a - ref.x_star[j])))))
        u_prev = u[j * 5]
    assert worst < 1e-9
    with pytest.raises(ValueError, match="measurement"):
        UkfOptions(measurement="fuzzy")


def _karnopp_numpy(params, x, u, d, h, n_sub, held=(False, False)):
    """The Karnopp process model written again from docs/model.md (Friction) on the independent numpy model;
    the motors in ``held`` (the IMM's held modes) put at rest at the start of each sub-step."""
    m = ind.ScaraModel(params, "none")
    Fc, Jm, Fs = (
        m.Fc + np.array([params.F_c1, params.F_c2]),
        m.Jm,
        params.stiction_ratio * np.array([params.F_c1, params.F_c2]),
    )
    x = np.array(x, float)
    held = np.asarray(held, bool)

    def net(x):
        return m.K * u - m.transmission_torque(x) / m.n - m.bm * x[6:8] + d

    def f(x, F, stuck):
        dx = m.deriv(x, u, d - F)
        dx[2:4][stuck] = 0.0
        dx[6:8][stuck] = 0.0
        return dx

    for _ in range(n_sub):
        x[6:8][held] = 0.0
        Tn = net(x)
        stuck = (held | (np.abs(x[6:8]) <= Fc * h / Jm)) & (np.abs(Tn) <= Fs)
        x[6:8][stuck] = 0.0
        dirn = np.where(stuck, 0.0, np.where(x[6:8] != 0.0, np.sign(x[6:8]), np.sign(Tn)))
        F = Fc * dirn
        k1 = f(x, F, stuck)
        k2 = f(x + 0.5 * h * k1, F, stuck)
        k3 = f(x + 0.5 * h * k2, F, stuck)
        k4 = f(x + h * k3, F, stuck)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        for i in range(2):
            if not stuck[i] and dirn[i] != 0.0 and x[6 + i] * dirn[i] <= 0.0:
                xz = x.copy()
                xz[6 + i] = 0.0
                if abs(net(xz)[i]) <= Fs[i]:
                    x = xz
    return x


def test_karnopp_process_model_equals_a_numpy_rewrite_and_sticks():
    """The compiled stick-slip model against an independent numpy one, over states that stick, slip,
    break loose and reverse; a motor at rest held by stiction does not move, and one pushed past it does."""
    from controller.ukf_model import process_model, propagate

    params = ScaraParams()
    p = process_model(params, "karnopp")
    rng = np.random.default_rng(5)
    x0 = np.array([math.pi + 1.2, math.pi - 1.2, 0, 0, 0, 0, 0, 0])
    x0[2:4] = x0[:2] * params.n
    kinds = {"stick": 0, "slip": 0}
    for _ in range(200):
        x = x0.copy()
        x[6:8] = rng.choice([0.0, 1.0], 2) * rng.normal(size=2) * rng.choice([1e-3, 0.05, 1.0])
        x[2:4] += rng.normal(size=2) * 1e-4  # deflection: some torque on the motors
        u = rng.normal(size=2) * rng.choice([0.005, 0.05])
        d = rng.normal(size=2) * 1e-3
        z = np.concatenate([x, d])
        out = np.empty(10)
        propagate(p, z, np.zeros(8), np.zeros(8), u, 2e-4, 5, out)
        ref = _karnopp_numpy(params, x, u, d, 2e-4, 5)
        assert np.max(np.abs(out[:8] - ref)) < 1e-12
        kinds["stick" if np.any(out[6:8] == 0.0) else "slip"] += 1
    assert min(kinds.values()) > 20  # both regimes covered
    # held: a motor at rest with a net torque below stiction stays exactly where it is
    z = np.concatenate([x0, [0.0, 0.0]])
    out = np.empty(10)
    hold = 0.9 * params.stiction_ratio * params.F_c1 / params.K1
    propagate(p, z, np.zeros(8), np.zeros(8), np.array([hold, 0.0]), 2e-4, 5, out)
    assert out[2] == x0[2] and out[6] == 0.0
    propagate(p, z, np.zeros(8), np.zeros(8), np.array([1.2 * hold / 0.9 * 1.1, 0.0]), 2e-4, 5, out)
    assert out[6] > 0.0 and out[2] > x0[2]
    with pytest.raises(ValueError, match="friction"):
        UkfOptions(friction="viscous")


@pytest.fixture(scope="module")
def recorded_stop(tmp_path_factory):
    """Through the end of the extension move (0.9 s), where the motors stick."""
    return record_fine(tmp_path_factory, 1.0)


@pytest.mark.parametrize("impl", ["filterpy", "compiled"])
def test_karnopp_filter_paths_agree_away_from_and_across_sticking(recorded_stop, impl):
    """filterpy's equations and the compiled ones with the stick-slip model, to 1e-9 during the move (no
    sigma point near a stick/slip switch) and through the stop, where the motors stick and round-off could
    put a sigma point on the other side of a switch (measured: 3.2e-10 moving, 2.0e-10 after the stop)."""
    ts, ref_fine, params = recorded_stop
    ref = ref_fine.every(5)
    base = {"update_rate": "encoder", "measurement": "interval", "friction": "karnopp"}
    plain, _ = replay_encoder_rate(ts, ref, ref_fine, params, UkfOptions(impl="filterpy", **base), False)
    other, _ = replay_encoder_rate(ts, ref, ref_fine, params, UkfOptions(impl=impl, **base))
    assert np.mean(ts["dtheta_m1"].to_numpy()[4500:] == 0.0) > 0.5  # the recording does stick
    assert np.max(np.abs(other - plain)) < 1e-9


def test_friction_level_states_replace_the_models_coulomb_level():
    """A sigma point's friction-level state acts exactly as the model's ``F_c`` moved by that much."""
    import dataclasses

    from controller.ukf_model import process_model, propagate

    params = ScaraParams()
    rng = np.random.default_rng(2)
    for friction in ("sigmoid", "karnopp"):
        for _ in range(20):
            x = np.array([math.pi + 1.2, math.pi - 1.2, 0, 0, 0, 0, 0, 0]) + rng.normal(size=8) * 1e-4
            x[2:4] = x[:2] * params.n + rng.normal(size=2) * 1e-3
            x[6:8] = rng.normal(size=2) * 0.05
            u, d, dF = rng.normal(size=2) * 0.05, rng.normal(size=2) * 1e-3, rng.uniform(0.0, 0.03, 2)
            out12, out10 = np.empty(12), np.empty(10)
            p12 = process_model(params, friction, friction_index=10)
            propagate(p12, np.concatenate([x, d, dF]), np.zeros(8), np.zeros(8), u, 2e-4, 5, out12)
            moved = dataclasses.replace(params, F_c1=params.F_c1 + dF[0], F_c2=params.F_c2 + dF[1])
            p10 = process_model(moved, friction)
            propagate(p10, np.concatenate([x, d]), np.zeros(8), np.zeros(8), u, 2e-4, 5, out10)
            assert np.array_equal(out12[:10], out10) and np.array_equal(out12[10:], dF)


def test_friction_estimating_filter_paths_agree(recorded_stop):
    """filterpy's batched equations equal its plain ones over the whole recording; the compiled ones equal
    filterpy's sample by sample, each sample started from the same state and covariance (synchronised), so that a
    sigma point that round-off puts on the other side of a stick/slip switch costs one sample, not the rest of the
    run. Measured on the recording through the stop: every sample within 3.5e-12 (none flipped); run on without
    synchronising, the two drifted apart by round-off to 1e-11 and a flip at 0.88 s then grew to 4.6e-2."""
    ts, ref_fine, params = recorded_stop
    ref = ref_fine.every(5)
    base = {"update_rate": "encoder", "measurement": "interval", "friction": "karnopp", "estimate_friction": True}
    plain, _ = replay_encoder_rate(ts, ref, ref_fine, params, UkfOptions(impl="filterpy", **base), False)
    batched, est = replay_encoder_rate(ts, ref, ref_fine, params, UkfOptions(impl="filterpy", **base))
    assert est.kf.x.shape == (12,) and np.max(np.abs(batched - plain)) < 1e-9
    a = UkfEstimator(ref, params, UkfOptions(impl="compiled", **base), ref_fine=ref_fine)
    b = UkfEstimator(ref, params, UkfOptions(impl="filterpy", **base), ref_fine=ref_fine)
    q = Q12
    th = ts[["theta_m1", "theta_m2"]].to_numpy()
    ys, u = q * np.round(th / q), ts[["u1", "u2"]].to_numpy()
    diffs, u_prev = [], np.zeros(2)
    for j in range(len(ts) // 5):
        ticks = np.arange(max((j - 1) * 5 + 1, 0), j * 5 + 1)
        meas = Measurement(j * 1e-3, ys[j * 5], None, ticks * 2e-4, ys[ticks])
        if j > 0:
            b.kf.x, b.kf.P = a.kf.x.copy(), a.kf.P.copy()
        diffs.append(np.max(np.abs(a.update(j, meas, u_prev) - b.update(j, meas, u_prev))))
        u_prev = u[j * 5]
    diffs = np.array(diffs)
    assert np.count_nonzero(diffs > 1e-9) <= 0.005 * len(diffs) and np.median(diffs) < 1e-12, diffs.max()


def test_friction_levels_converge_to_the_plants(tmp_path):
    """With the plant's Coulomb friction at 0.02 N m (the model says 0.003), the estimated levels end near 0.02."""
    out = tmp_path / "run"
    sets = [
        "plant.parameters.F_c1=0.02",
        "plant.parameters.F_c2=0.02",
        "controller.estimator.ukf.estimate_friction=true",
    ]
    main(
        [
            "run",
            str(SCENARIOS / "mpc_ukf_switched_12bit.yaml"),
            "--out",
            str(out),
            "--quiet",
            *sum((["--set", s] for s in sets), []),
        ]
    )
    c = pd.read_parquet(out / "controller.parquet")
    end = c[["friction_0", "friction_1"]].to_numpy()[-500:]
    assert np.all(np.abs(end - 0.02) < 0.25 * 0.02), end.mean(axis=0)


@pytest.mark.parametrize("payload", [0.0, 0.3])
def test_the_payload_estimate_converges_to_the_plants(tmp_path, payload):
    """At 16 bits with the plant's payload at 0 or 0.3 kg (the model says 0.15), the estimated payload starts
    at the model's and ends within 5 g of the plant's."""
    out = tmp_path / "run"
    sets = [f"plant.parameters.M_L={payload}", "controller.estimator.ukf.estimate_payload=true",
            "controller.estimator.ukf.payload_walk_std=0.005", "controller.estimator.ukf.payload_init_std=0.15",
            "duration=2.5"]  # fmt: skip
    main(["run", str(SCENARIOS / "mpc_ukf_switched_16bit.yaml"), "--out", str(out), "--quiet",
          *sum((["--set", s] for s in sets), [])])  # fmt: skip
    c = pd.read_parquet(out / "controller.parquet")
    assert abs(c["payload"].to_numpy()[-1] - payload) < 0.005, c["payload"].to_numpy()[-1]
    assert abs(c["payload"].to_numpy()[0] - 0.15) < 0.05  # it started from the model's value


def test_payload_state_acts_as_the_models_payload_moved():
    """The payload state changes every lumped inertia as ``M_L`` does (docs/model.md), alone and with the
    friction levels before it in the state."""
    import dataclasses

    from controller.ukf_model import process_model, propagate

    params = ScaraParams()
    rng = np.random.default_rng(4)
    for friction_index, payload_index in ((-1, 10), (10, 12)):
        p = process_model(params, "karnopp", friction_index, payload_index)
        for dm in (-0.15, -0.05, 0.1):
            x = np.array([math.pi + 1.2, math.pi - 1.2, 0, 0, 0.3, -0.2, 0, 0])
            x[2:4] = x[:2] * params.n + rng.normal(size=2) * 1e-3
            x[6:8] = x[4:6] * params.n
            u, d = rng.normal(size=2) * 0.5, np.zeros(2)
            extra = [0.0, 0.0, dm] if friction_index >= 0 else [dm]
            z = np.concatenate([x, d, extra])
            out, ref = np.empty(len(z)), np.empty(10)
            propagate(p, z, np.zeros(8), np.zeros(8), u, 2e-4, 5, out)
            moved = process_model(dataclasses.replace(params, M_L=params.M_L + dm), "karnopp")
            propagate(moved, np.concatenate([x, d]), np.zeros(8), np.zeros(8), u, 2e-4, 5, ref)
            assert np.allclose(out[:10], ref, rtol=1e-12, atol=1e-13) and out[-1] == dm
            assert np.max(np.abs(out[4:6] - x[4:6])) > 1e-6  # the arms did accelerate: the test sees inertia
