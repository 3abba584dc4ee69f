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


def test_amplifier_figures_follow_each_amplifiers_served_motor():
    """Per amplifier: its hand-overs per second (only where its own served motor changes), and the peak and RMS
    of its output (the served motor's command); no switch rate without a declared pattern."""
    import pandas as pd

    from controller.topology import Topology
    from cosim.results.metrics import amplifier_figures, flat_metrics

    topo = Topology(((1, 2), (3,)), K=3)  # amplifier 1 shares motors 1 and 2; amplifier 2 serves motor 3 alone
    # controller samples at 1 kHz, 2 plant steps each: patterns 0 (motor 1), 0, 1 (motor 2), 0
    pattern = np.repeat([0, 0, 1, 0], 2).astype(float)
    u1 = np.where(pattern == 0, 2.0, 0.0)
    u2 = np.where(pattern == 1, -4.0, 0.0)
    ts = pd.DataFrame({"pattern": pattern, "u1": u1, "u2": u2, "u3": np.full(8, 1.0)})
    f = amplifier_figures(ts, topo, ratio=2, rate_hz=1000.0)
    assert f["switch_rate_hz"] == [2 / 0.004, 0.0]  # two hand-overs in 4 ms; the lone motor never
    assert f["u_peak_v"] == [4.0, 1.0]
    assert f["u_rms_v"][0] == pytest.approx(math.sqrt((6 * 4.0 + 2 * 16.0) / 8)) and f["u_rms_v"][1] == 1.0
    assert flat_metrics({"amplifiers": f})["amplifiers.u_peak_v.a2"] == 1.0
    ts["pattern"] = np.nan  # an open-loop run declares none
    assert amplifier_figures(ts, topo, 2, 1000.0)["switch_rate_hz"] == [None, None]
