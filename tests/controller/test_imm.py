"""The IMM over the motors' held and free modes (``friction: karnopp_imm``, ``csrc/imm.c``): the C sample against
a numpy IMM built on the UKF's compiled steps, and what its mode probabilities say."""

import dataclasses

import numpy as np
import pytest

from controller.base import Measurement
from controller.ukf import UkfEstimator, UkfOptions, interval_update_numpy, noise_matrices
from controller.ukf_fast import CompiledUKF, MerwePoints
from controller.ukf_model import process_model
from tests.controller.test_ukf import Q12, record_fine

MODES = 4  # bit m of a mode's index holds motor m


@pytest.fixture(scope="module")
def recorded_stop(tmp_path_factory):
    """Through the end of the extension move (0.9 s) into the dwell, where the motors stick."""
    return record_fine(tmp_path_factory, 1.1)


def _latched(ts, j, q=Q12):
    th = ts[["theta_m1", "theta_m2"]].to_numpy()
    ys = q * np.round(th / q)
    ticks = np.arange(max((j - 1) * 5 + 1, 0), j * 5 + 1)
    return Measurement(j * 1e-3, ys[j * 5], None, ticks * 2e-4, ys[ticks]), ticks, ys[ticks]


def imm_numpy(ts, ref, ref_fine, params, opts, n):
    """Blom and Bar-Shalom's IMM written out in numpy over the compiled UKF predict (one per mode, its model
    holding the mode's motors) and the numpy interval update; the first sample as the plain filter's."""
    plain = UkfEstimator(ref, params, dataclasses.replace(opts, friction="karnopp"), ref_fine=ref_fine)
    meas, _, _ = _latched(ts, 0)
    plain.update(0, meas, np.zeros(2))
    nz = plain.nz
    xs = [plain.kf.x.copy() for _ in range(MODES)]
    Ps = [plain.kf.P.copy() for _ in range(MODES)]
    mu = np.full(MODES, 1.0 / MODES)
    leave = [opts.stick_prob, opts.release_prob]  # from free, from held
    Pi = np.array([[np.prod([1 - leave[(i >> b) & 1] if (i >> b) & 1 == (j >> b) & 1 else leave[(i >> b) & 1]
                             for b in range(2)]) for j in range(MODES)] for i in range(MODES)])  # fmt: skip
    models = []
    for r in range(MODES):
        m = process_model(params, "karnopp", opts.friction_index, opts.payload_index)
        m.held = r
        models.append(m)
    pts = MerwePoints(nz, opts.alpha, opts.beta, opts.kappa)
    ukf = CompiledUKF(pts, noise_matrices(opts, params, ref_fine.dt)[0], np.eye(2))
    u = ts[["u1", "u2"]].to_numpy()
    out, held = [ref.x_star[0] + plain.kf.x[:8]], [mu.copy()]
    for j in range(1, n):
        _, ticks, ys = _latched(ts, j)
        prev = np.concatenate([[max(ticks[0] - 1, 0)], ticks])
        for k in range(len(ticks)):
            cbar = Pi.T @ mu
            x0, P0 = [], []
            for r in range(MODES):
                w = Pi[:, r] * mu / cbar[r]
                xm = sum(w[i] * xs[i] for i in range(MODES))
                x0.append(xm)
                P0.append(sum(w[i] * (Ps[i] + np.outer(xs[i] - xm, xs[i] - xm)) for i in range(MODES)))
            ll = np.empty(MODES)
            for r in range(MODES):
                ukf.x, ukf.P = x0[r].copy(), P0[r].copy()
                ukf.predict(models[r], ref_fine.x_star[prev[k]], ref_fine.x_star[prev[k + 1]], u[(j - 1) * 5], 2e-4, 1)
                x, P = ukf.x.copy(), ukf.P.copy()
                ll[r] = interval_update_numpy(x, P, ys[k] - ref_fine.theta_m[ticks[k]], Q12)
                xs[r], Ps[r] = x, 0.5 * (P + P.T)
            mu = cbar * np.exp(ll - ll.max())
            mu /= mu.sum()
        xm = sum(mu[r] * xs[r] for r in range(MODES))
        out.append(ref_fine.x_star[ticks[-1]] + xm[:8])
        held.append(mu.copy())
    return np.array(out), np.array(held)


def test_the_c_imm_equals_a_numpy_imm_from_start_up_through_the_move_into_the_dwell(recorded_stop):
    """The C library's sample (the exported controller runs the same) against the numpy IMM over 1.1 s: start-up
    at standstill, the move, its stop and the dwell, where the motors stick: estimates and mode probabilities
    to 1e-9. And the probabilities say what the plant does: a motor turning faster than 0.5 rad/s is held with
    probability below 1e-6, and above 0.1 on nine in ten of the samples it stands still."""
    ts, ref_fine, params = recorded_stop
    ref = ref_fine.every(5)
    opts = UkfOptions(update_rate="encoder", measurement="interval", friction="karnopp_imm", stick_prob=0.01,
                      release_prob=0.03)  # fmt: skip
    n = len(ts) // 5
    est = UkfEstimator(ref, params, opts, ref_fine=ref_fine)
    got, mu = [], []
    u = ts[["u1", "u2"]].to_numpy()
    for j in range(n):
        meas, _, _ = _latched(ts, j)
        got.append(est.update(j, meas, np.zeros(2) if j == 0 else u[(j - 1) * 5]))
        mu.append(est.kf.mode_p.copy())
    want, want_mu = imm_numpy(ts, ref, ref_fine, params, opts, n)
    assert np.max(np.abs(np.array(got) - want)) < 1e-9
    assert np.max(np.abs(np.array(mu) - want_mu)) < 1e-9
    held = np.array([[m[1] + m[3], m[2] + m[3]] for m in mu])
    rate = ts[["dtheta_m1", "dtheta_m2"]].to_numpy()[::5][:n]
    fast, still = np.abs(rate) > 10.0, rate == 0.0
    assert fast.sum() > 200 and still.sum() > 200  # both happen, on both motors
    assert np.all(held[fast] < 1e-6) and np.mean(held[still] > 0.1) > 0.9
    assert est.info()["held"].shape == (2,)


def test_the_imm_is_refused_where_it_cannot_run():
    for bad, key in (({"update_rate": "controller"}, "update_rate"), ({"measurement": "point"}, "measurement"),
                     ({"impl": "filterpy"}, "impl"), ({"stick_prob": 1.5}, "stick_prob"),
                     ({"release_prob": -0.1}, "release_prob")):  # fmt: skip
        base = {"update_rate": "encoder", "measurement": "interval", "friction": "karnopp_imm"}
        with pytest.raises(ValueError, match=key):
            UkfOptions(**{**base, **bad})
