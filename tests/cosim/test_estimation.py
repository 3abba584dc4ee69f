"""The estimator's diagnosis (cosim.results.estimation): modes and events from the true motor velocity, and
the load error the estimate alone makes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.results.estimation import diagnose_window, estimate_load_error, motor_events

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def test_modes_and_events_from_the_velocity():
    t = np.arange(10.0)
    v = np.array([0.0, 0.0, 1.0, 2.0, -1.0, -2.0, 0.0, 0.0, 3.0, 0.5])
    ev = motor_events(t, v)
    assert ev.stuck.tolist() == [True, True, False, False, False, False, True, True, False, False]
    assert ev.breakaway.tolist() == [2.0, 8.0] and ev.stick.tolist() == [6.0] and ev.reversal.tolist() == [4.0]
    assert ev.last_before(5.0) == ("reversal", 4.0) and ev.last_before(7.5) == ("stick", 6.0)
    assert ev.last_before(1.0) is None


def test_the_load_error_of_an_estimate():
    theta = np.array([[0.3, 1.2], [0.5, 0.9]])
    assert np.all(estimate_load_error(theta, theta, 0.3, 0.25) == 0.0)
    # the distance between the two load positions, linear in a small angle error
    from controller.model import load_position

    d1 = estimate_load_error(theta + [2e-6, -1e-6], theta, 0.3, 0.25)
    d2 = estimate_load_error(theta + [4e-6, -2e-6], theta, 0.3, 0.25)
    x, y = load_position(theta[:, 0] + 2e-6, theta[:, 1] - 1e-6, 0.3, 0.25)
    x0, y0 = load_position(theta[:, 0], theta[:, 1], 0.3, 0.25)
    assert d1 == pytest.approx(np.hypot(x - x0, y - y0), rel=1e-12)
    assert d2 == pytest.approx(2 * d1, rel=1e-4) and np.all(d1 > 0.3e-6)


@pytest.fixture(scope="module")
def short_run():
    return cosim.run(SCENARIOS / "mpc_ukf_switched_12bit.yaml", set={"duration": 0.4})


def test_a_window_of_a_run(short_run):
    d = diagnose_window(short_run, "start", (0.0, 0.1))
    ts, ctrl = short_run.timeseries, short_run.controller
    k = int(np.argmin(np.abs(ctrl["t"].to_numpy() - d.t_worst)))
    row = int(round(d.t_worst / float(ts["t"].iloc[1])))
    # the worst sample is the true error's worst in the window, and the estimate's error there is its own
    inside = ctrl["t"].between(0.0, 0.1).to_numpy()
    rows = np.rint(ctrl["t"].to_numpy() / float(ts["t"].iloc[1])).astype(int)
    assert d.e_abs_max == pytest.approx(ts["e_abs"].to_numpy()[rows][inside].max())
    theta = ts[["theta1", "theta2"]].to_numpy()[[row]]
    assert d.e_est_at_worst == pytest.approx(estimate_load_error(ctrl[["xhat_0", "xhat_1"]].to_numpy()[[k]], theta,
                                                                 0.3, 0.25)[0])  # fmt: skip
    assert d.e_est_at_worst <= d.e_est_max and all(0.0 <= s <= 1.0 for s in d.stuck)
    # at the start the arm rests: both motors stuck at t = 0, then the move breaks them loose
    assert d.last_event[0] is None or d.last_event[0][0] in ("breakaway", "stick", "reversal")
    assert len(d.u_rms) == 2 and d.u_rms[0] > 0 and len(d.arm_rate_rms) == 2 and len(d.breakaways) == 2
    # a run without estimates (the LTI): the motors' figures, the estimate's NaN
    lti = diagnose_window(cosim.run(SCENARIOS / "lti_switched_12bit.yaml", set={"duration": 0.05}), "w", (0.0, 0.05))
    assert np.isnan(lti.e_est_max) and lti.by_mode == {} and lti.u_rms[0] > 0
