"""The MPC on the four-axis machine: the pick-and-place scenario's specs at three payloads, the amplifiers'
contract on several wirings (with the MPC and the switched LTI), every wiring of the four motors, and the
exact MIQP (CVXPY with SCIP against the C enumeration) on instances from its loop."""

from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import cosim
from controller.miqp import MiqpFormulation
from controller.qp import solve_sequences, tie_band
from controller.topology import Topology
from cosim.bench.suite import _record_instances
from cosim.scenario import parse_scenario

PICK_PLACE = Path(__file__).resolve().parents[2] / "scenarios" / "scara4_pick_place.yaml"
FULL = "controller.estimator={kind: full_state}"  # the whole block: the scenario's has UKF options
TIGHT = [f"{where}.parameters.{k}={v}" for where in ("plant", "controller.model") for k, v in
         (("u_m", -1.5), ("u_M", 1.5))]  # fmt: skip


@pytest.mark.parametrize("payload", [0.0, 0.15, 0.3])
def test_pick_and_place_with_full_state_holds_every_spec(payload, tmp_path):
    """The model is told 0.15 kg; the plant carries 0, 0.15 or 0.3 kg."""
    scn = cosim.load_scenario(PICK_PLACE, set=[f"plant.parameters.M_L={payload}", FULL])
    run = cosim.run(scn, out=tmp_path / "r")
    assert run.status == "completed" and run.passed, run.summary["specs"]
    specs = {s["name"]: s for s in run.summary["specs"]}
    assert {"place_xy", "place_z", "pick_xy", "pick_z", "extend_line", "retract_line"} <= set(specs)
    assert all(not s["skipped"] for s in specs.values())
    assert specs["pick_z"]["window"] == pytest.approx([2.65, 2.95])  # a segment's window, in seconds
    ts = run.timeseries
    assert np.ptp(ts["z"]) > 0.019 and np.ptp(ts["psi"]) > 1.5  # the lift stroked, the hand turned


def test_pick_and_place_on_the_encoders_holds_every_spec(tmp_path):
    """The bundled scenario as it is: the UKF on the four encoders (12, 12, 16 and 16 bit), the model's payload."""
    run = cosim.run(cosim.load_scenario(PICK_PLACE), out=tmp_path / "r")
    assert run.status == "completed" and run.passed, run.summary["specs"]
    c = run.controller
    t = c["t"].to_numpy()
    ts = run.timeseries.set_index("t").reindex(t, method="nearest")
    dwell = ((t >= 1.15) & (t <= 1.45)) | ((t >= 2.65) & (t <= 2.95))
    for i, name in ((2, "z"), (6, "theta_m3")):  # the lift's estimate within a micrometre, a code, in the dwells
        err = np.abs(c[f"xhat_{i}"].to_numpy() - ts[name].to_numpy())[dwell]
        assert err.max() < (1e-6 if name == "z" else 2 * np.pi / 2**16 * 10), name


def partitions(items):
    """Every partition of ``items`` into non-empty blocks (15 for four motors)."""
    if not items:
        yield []
        return
    first, rest = items[0], items[1:]
    for k in range(len(rest) + 1):
        for others in combinations(rest, k):
            left = [m for m in rest if m not in others]
            for tail in partitions(left):
                yield [[first, *others], *tail]


def check_contract(ts: pd.DataFrame, topo: Topology) -> None:
    """At every plant step: the recorded pattern serves one motor per amplifier, every other motor at 0 V."""
    u = ts[[f"u{m}" for m in range(1, topo.K + 1)]].to_numpy()
    pattern = ts["pattern"].to_numpy()
    assert np.all((pattern >= 0) & (pattern < topo.n_pat))
    served = np.array([topo.served(int(p)) for p in pattern])
    assert np.all(u[~served] == 0.0)
    assert np.all(served.reshape(len(ts), -1).sum(axis=1) == topo.n_amp)


WIRINGS = [[[1, 2], [3, 4]], [[1, 3], [2, 4]], [[1, 2, 3, 4]], [[1], [2], [3, 4]]]


@pytest.mark.parametrize("kind", ["mpc", "lti"])
@pytest.mark.parametrize("wiring", WIRINGS, ids=lambda w: str(w).replace(" ", ""))
def test_the_amplifiers_contract_holds_every_sample(wiring, kind, tmp_path):
    rate = {"mpc": 1000, "lti": 5000}[kind]
    scn = cosim.load_scenario(PICK_PLACE, set={"duration": 1.2, "controller.amplifiers": wiring,
                                               "controller.kind": kind, "controller.rate_hz": rate})  # fmt: skip
    run = cosim.run(scn, out=tmp_path / "r")
    assert run.status == "completed" and run.summary["metrics"]["sharing_violations"] == 0
    topo = Topology.of(wiring, 4)
    check_contract(run.timeseries, topo)
    if topo.shares:
        assert run.summary["metrics"]["switches"] > 100  # the amplifiers did take turns


def test_every_wiring_validates_and_runs(tmp_path):
    wirings = list(partitions([1, 2, 3, 4]))
    assert len(wirings) == 15 and len({str(w) for w in wirings}) == 15
    base = cosim.load_scenario(PICK_PLACE).resolved()
    for i, wiring in enumerate(wirings):
        data = {**base, "duration": 0.06, "controller": {**base["controller"], "amplifiers": wiring}}
        scn = parse_scenario(data)
        assert scn.topology.n_amp == len(wiring)
        run = cosim.run(scn, out=tmp_path / f"w{i}")
        assert run.status == "completed", wiring
        check_contract(run.timeseries, scn.topology)


def _label(k, t, z, lb, ub):
    if k < 10:
        return "startup"
    if np.any(np.isclose(z, lb, atol=1e-9, rtol=0) | np.isclose(z, ub, atol=1e-9, rtol=0)):
        return "bound"
    if 1.15 <= t <= 1.45 or 2.65 <= t <= 2.95:
        return "dwell"  # the lift held against gravity while the arm stands
    return "move"


def test_the_miqp_on_scip_equals_the_c_enumeration():
    """Instances of the loop at +-10 V and at +-1.5 V (bounds active): start-up, the moves, the z dwells under
    gravity and bound-active plans; CVXPY's Boolean MIQP (one served motor per amplifier and sample, solved by
    SCIP) returns the enumeration's optimal cost, and its sequence or one that ties with it."""
    rng = np.random.default_rng(31)
    picked = []
    for extra in ([FULL], [FULL, *TIGHT]):
        ctx, calls, _ = _record_instances(PICK_PLACE, 3.2, extra)
        d, topo, Ns = ctx.controller.data, ctx.controller.topology, ctx.controller.opts.Ns
        pools: dict[str, list] = {"startup": [], "move": [], "dwell": [], "bound": []}
        for k, f, const, _c, _u, seqs, last in calls:
            z = np.empty(topo.K * d.N)
            row, cost, _, st = solve_sequences(d.H[k], f, const, d.lb[k], d.ub[k], -d.u_star_stack[k], seqs, topo, z)
            assert st == 0
            pools[_label(k, k * 1e-3, z, d.lb[k], d.ub[k])].append((k, f, const, seqs, last, row, cost))
        for name, pool in pools.items():
            take = rng.choice(len(pool), size=min(3, len(pool)), replace=False) if pool else []
            picked += [(d, topo, Ns, name, *pool[i]) for i in take]
    labels = {p[3] for p in picked}
    assert labels == {"startup", "move", "dwell", "bound"}, labels
    forms, ties = {}, 0
    for d, topo, Ns, name, k, f, const, seqs, last, row, cost in picked:
        form = forms.setdefault(id(d), MiqpFormulation(d.N, Ns, topo, "SCIP"))
        z = np.empty(topo.K * d.N)
        args = (d.H[k], f, const, d.lb[k], d.ub[k], -d.u_star_stack[k])
        r2, c2, _, st = form.solve(*args, seqs, last, z)
        assert st == 0 and abs(c2 - cost) <= 1e-9 * abs(cost) + 1e-300, (name, k)
        if r2 != row:  # another sequence within the tie band (1e-9): at start-up the arm's motors cost ~1e-20
            assert r2 > row and solve_sequences(*args, seqs[r2 : r2 + 1], topo, z)[1] <= tie_band(cost), (name, k)
            ties += 1
    assert ties <= len(picked) // 2  # most instances have one optimal sequence, and it is the same


def test_same_scenario_same_numbers(tmp_path):
    scn = cosim.load_scenario(PICK_PLACE, set={"duration": 0.5})
    a = cosim.run(scn, out=tmp_path / "a").timeseries
    b = cosim.run(scn, out=tmp_path / "b").timeseries
    pd.testing.assert_frame_equal(a, b)
