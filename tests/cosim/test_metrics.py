import math

import numpy as np
import pytest

from cosim.results.metrics import count_switches, evaluate_specs, load_errors
from cosim.scenario import SpecCfg

L, E = 0.3, 0.25


def test_radial_error_is_not_a_line_error_and_tangential_is():
    th = np.array([math.pi + 0.5]), np.array([math.pi - 0.5])
    # radial: change alpha only
    r = load_errors(th[0] + 1e-4, th[1] - 1e-4, th[0], th[1], L, E)
    assert abs(r["e_line"][0]) < 1e-12 and r["e_abs"][0] > 1e-5
    # tangential: change phi only -> |e_line| == e_abs == R dphi (to first order)
    t = load_errors(th[0] + 1e-5, th[1] + 1e-5, th[0], th[1], L, E)
    R = 2 * L * math.cos(0.5) + E
    assert t["e_line"][0] == pytest.approx(R * 1e-5, rel=1e-4)
    assert t["e_abs"][0] == pytest.approx(abs(t["e_line"][0]), rel=1e-6)


def test_specs_windows_and_skipping():
    t = np.linspace(0, 1.0, 1001)
    sig = {"e_abs": np.where(t > 0.5, 2e-5, 1e-6), "e_line": -2e-3 * np.ones_like(t)}
    specs = [
        SpecCfg(name="a", signal="e_abs", max=1e-5, window=[0.1, 0.4]),
        SpecCfg(name="b", signal="e_abs", max=1e-5, window=[0.6, 0.9]),
        SpecCfg(name="c", signal="e_abs", max=1e-5, window=[2.3, 2.8]),
        SpecCfg(name="d", signal="e_line", abs_max=1e-3),
    ]
    a, b, c, d = evaluate_specs(specs, t, sig, t_end=1.0)
    assert a.passed and not b.passed and b.value == 2e-5
    assert c.skipped and c.passed is None and c.value is None
    assert not d.passed and d.value == pytest.approx(2e-3)  # abs_max uses |e|


def test_count_switches():
    assert count_switches(np.array([1, 0, 1, 0])) == 3
    assert count_switches(np.array([1, 1, 1])) == 0
    assert count_switches(np.array([np.nan, np.nan])) == 0


def test_motor_moving_fraction_counts_steps_above_one_percent_of_a_code():
    from types import SimpleNamespace

    import pandas as pd

    from cosim.results.metrics import motor_moving_fraction

    q = 2 * np.pi / 4096
    t = np.arange(0, 2.0, 2e-4)
    th1 = np.zeros_like(t)
    win = (t >= 1.0) & (t <= 1.5)
    moving = np.flatnonzero(win)[::50]  # 2 % of the window's samples step by 2 % of a code
    for i in moving:
        th1[i:] += 0.02 * q
    th2 = np.cumsum(np.full_like(t, 0.005 * q))  # creeps by 0.5 % of a code a sample: "still"
    ts = pd.DataFrame({"t": t, "theta_m1": th1, "theta_m2": th2})
    specs = [
        SimpleNamespace(name="w", span=(1.0, 1.5)),
        SimpleNamespace(name="line", span=None),
        SimpleNamespace(name="late", span=(3.0, 3.5)),
    ]
    out = motor_moving_fraction(ts, specs, q)
    assert set(out) == {"w"}  # only windowed specs the run reached
    assert out["w"][0] == pytest.approx(len(moving) / win.sum(), rel=1e-9) and out["w"][1] == 0.0
