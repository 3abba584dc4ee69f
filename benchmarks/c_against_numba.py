"""The controller's C library against the numba kernels it replaced, on the same instances, in one process.

    pip install numba && python benchmarks/c_against_numba.py [--repeat 3] [--record tests/data/ukf_steps.npz]

Instances: every MPC call of 1.5 s of ``mpc_fullstate_switched`` (Ns = 3), the same calls over the full
2^10 set (branch and bound), 1.5 s of ``mpc_fullstate_switched_tight`` at Ns = 10 (voltage bound active),
and every UKF call of 1.5 s of the bundled ``mpc_ukf_switched_12bit`` estimator (encoder rate, interval
codes, Karnopp friction), summed per 1 ms sample. Both implementations are timed call for call, in turns
(C pass, numba pass, ...), each figure the median over the passes of p50, p99 and max.

Agreement: the MPC's sequence, cost and plan, and the UKF's state and covariance after each call, per
instance. ``--record`` writes a stratified subset of UKF calls (four estimator configurations) with the
numba kernels' answers, which ``tests/controller/test_clib.py`` checks the C against.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

UKF_VARIANTS = {  # name: (scenario, overrides)
    "bundled_12bit": ("mpc_ukf_switched_12bit", []),
    "bundled_16bit": ("mpc_ukf_switched_16bit", []),
    "point_sigmoid_1khz": (
        "mpc_ukf_switched_12bit",
        [
            "controller.estimator.ukf.update_rate=controller",
            "controller.estimator.ukf.measurement=point",
            "controller.estimator.ukf.friction=sigmoid",
        ],
    ),
    "friction_payload_states": (
        "mpc_ukf_switched_12bit",
        [
            "controller.estimator.ukf.estimate_friction=true",
            "controller.estimator.ukf.estimate_payload=true",
            "controller.estimator.ukf.measurement=point",
        ],
    ),
}


def _stats(a) -> dict:
    a = np.asarray(a) * 1e6
    return {"p50_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "max_us": float(a.max())}


def _median_passes(passes: list[dict]) -> dict:
    return {k: float(np.median([p[k] for p in passes])) for k in passes[0]}


# ---- MPC -------------------------------------------------------------------------------------------------


def _mpc_instances(seconds: float):
    from controller.mpc_data import MpcData, MpcOptions
    from controller.switching import switching_set
    from cosim.bench.suite import _record_instances

    scen = ROOT / "scenarios"
    ctx, calls, _ = _record_instances(scen / "mpc_fullstate_switched.yaml", seconds)
    d3 = ctx.controller.data
    d_full = MpcData(ctx.ref_ctrl, ctx.params, MpcOptions(N=10, Ns=10), d3.H.shape[0])
    full = switching_set(10, 10)
    ctx_t, calls_t, _ = _record_instances(scen / "mpc_fullstate_switched_tight.yaml", seconds, ["controller.mpc.Ns=10"])
    sets = {
        "mpc_ns3": (d3, [(k, f, c0, seqs) for (k, f, c0, _c, _u, seqs, _l) in calls]),
        "mpc_full": (d_full, [(k, f, c0, full) for (k, f, c0, _c, _u, _s, _l) in calls]),
        "mpc_full_tight": (ctx_t.controller.data, [(k, f, c0, full) for (k, f, c0, _c, _u, _s, _l) in calls_t]),
    }
    return sets


def _mpc_solvers(d, full: bool):
    """``(c_solve, numba_solve)``: each ``(k, f, c0, seqs) -> (row, cost, z)``, keeping its own warm start.
    The C is called as the product calls it per instance (:class:`controller.backends.FastBackend`)."""
    from numba_kernels import qp as nq
    from numba_kernels import qp_bb as nb

    from controller.backends import FastBackend

    N = d.N
    z_n = np.zeros(2 * N)
    fast = FastBackend(d)
    last = {"n": -1}

    def c_solve(k, f, c0, seqs):
        sol = fast.solve(k, f, c0, None, None, seqs, None)
        return sol.seq_index, sol.cost, sol.z

    def n_solve(k, f, c0, seqs):
        zfix = -d.u_star_stack[k]
        if full:
            b = last["n"]
            hint = -1 if b < 0 else ((b << 1) & (2**N - 1)) | (1 - (b & 1))
            code, cost, *_ = nb.solve_full_bb(d.H[k], f, c0, d.lb[k], d.ub[k], zfix, N, hint, z_n)
            last["n"] = int(code)
            return 2**N - 1 - int(code), cost, z_n.copy()
        row, cost, *_ = nq.solve_sequences(d.H[k], f, c0, d.lb[k], d.ub[k], zfix, seqs, True, z_n)
        return row, cost, z_n.copy()

    return c_solve, n_solve


def bench_mpc(sets, repeat: int) -> dict:
    out = {}
    for name, (d, calls) in sets.items():
        full = name != "mpc_ns3"
        c_solve, n_solve = _mpc_solvers(d, full)
        agree = 0
        for args in calls:  # agreement, in order (the warm starts follow the same path)
            rc, cc, zc = c_solve(*args)
            rn, cn, zn = n_solve(*args)
            agree += rc == rn and abs(cc - cn) <= 1e-12 * abs(cn) + 1e-300 and np.array_equal(zc, zn)
        passes = {"c": [], "numba": []}
        for _ in range(repeat):
            for impl, fn in (("c", c_solve), ("numba", n_solve)):
                t = np.empty(len(calls))
                for i, args in enumerate(calls):
                    t0 = time.perf_counter()
                    fn(*args)
                    t[i] = time.perf_counter() - t0
                passes[impl].append(_stats(t))
        out[name] = {
            "n": len(calls),
            "agree": int(agree),
            "c": _median_passes(passes["c"]),
            "numba": _median_passes(passes["numba"]),
        }
    return out


# ---- UKF ----------------------------------------------------------------------------------------------


class _Recorder:
    """Patches :class:`controller.cest.CompiledEstimator` to record every sample with the state before and after."""

    def __init__(self):
        self.samples = []

    def __enter__(self):
        from controller import cest

        self.cls = cest.CompiledEstimator
        self.orig = self.cls.update
        rec = self

        def update(est, j, y, u_prev, ys=None, tick0=0):
            before = (est.x.copy(), est.P.copy())
            out = rec.orig(est, j, y, u_prev, ys, tick0)
            rec.samples.append(
                {
                    "est": est,
                    "j": j,
                    "prev_j": getattr(est, "_last_j", -1),
                    "y": np.array(y, float),
                    "u": np.array(u_prev, float),
                    "ys": None if ys is None else np.array(ys, float),
                    "tick0": int(tick0),
                    "before": before,
                    "after": (est.x.copy(), est.P.copy()),
                }
            )
            est._last_j = j
            return out

        self.cls.update = update
        self.reset = self.cls.reset

        def reset(est):
            est._last_j = -1
            return rec.reset(est)

        self.cls.reset = reset
        return self

    def __exit__(self, *exc):
        self.cls.update = self.orig
        self.cls.reset = self.reset


def record_ukf_samples(scenario: str, overrides, seconds: float) -> list[dict]:
    from cosim.runner import execute, prepare
    from cosim.scenario_files import load_scenario

    scn, base = load_scenario(
        ROOT / "scenarios" / f"{scenario}.yaml", [f"duration={seconds}", "options.isolate=false", *overrides]
    )
    with _Recorder() as rec:
        ctx = prepare(scn, base, scenario)
        rec.samples.clear()  # the estimator's warm-up
        execute(ctx)
    return rec.samples


def kernel_ops(sample) -> list[tuple[str, tuple]]:
    """The UKF kernel calls one sample makes (the estimator's logic, as ``csrc/est.c`` runs it)."""
    est, j, prev_j = sample["est"], sample["j"], sample["prev_j"]
    s, a = est.setup, est.arrays
    last = s.n_ref - 1
    ops: list[tuple[str, tuple]] = []
    if s.encoder_rate and prev_j >= 0 and sample["ys"] is not None:
        lastf = s.n_fine - 1
        ticks = np.minimum(sample["tick0"] + np.arange(len(sample["ys"])), lastf)
        prev = np.concatenate([[max(ticks[0] - 1, 0)], ticks])
        args = (a["Q_fine"], a["p"], a["x_star_fine"][prev], a["theta_m_fine"][ticks], sample["u"], s.dt_fine)
        return [("encoder_steps", (*args, sample["ys"], s.q, bool(s.interval)))]
    k = min(j, last)
    if prev_j >= 0:
        xs0, xs1 = a["x_star"][min(prev_j, last)], a["x_star"][k]
        ops.append(("predict", (a["p"], xs0, xs1, sample["u"], s.Ts / s.n_sub, s.n_sub)))
    else:
        ops.append(("prime", ()))
    z = sample["y"] - a["theta_m"][k]
    ops.append(("interval", (z, s.q)) if s.interval else ("update", (z,)))
    ops.append(("symmetrise", ()))
    return ops


def run_c(kf, ops, x, P):
    """The ops on :class:`controller.ukf_fast.CompiledUKF` (the C kernels), from ``x, P``."""
    kf.x, kf.P = x.copy(), P.copy()
    for name, args in ops:
        if name == "symmetrise":
            kf.P = 0.5 * (kf.P + kf.P.T)
        else:
            getattr(kf, name)(*args)
    return kf.x, kf.P


def run_numba(consts, ops, x, P):
    """The ops on the numba kernels, from ``x, P``."""
    from numba_kernels import ukf_fast as nf

    Wm, Wc, scale, Q, R = consts
    x, P = x.copy(), P.copy()
    sig = np.empty((2 * len(x) + 1, len(x)))
    sig_f = np.empty_like(sig)
    for name, args in ops:
        if name == "encoder_steps":
            Qf, p, xs, thm, u, h, ys, q, interval = args
            nf._encoder_steps(x, P, Qf, R, Wm, Wc, scale, p, xs, thm, u, h, ys, sig, sig_f, q, interval)
        elif name == "predict":
            nf._predict(x, P, Q, Wm, Wc, scale, *args[:4], args[4], args[5], sig, sig_f)
        elif name == "prime":
            nf._sigma_points(x, P, scale, sig_f)
        elif name == "interval":
            nf.interval_pair(x, P, np.asarray(args[0], float), args[1])
        elif name == "update":
            nf._update(x, P, R, Wm, Wc, sig_f, np.asarray(args[0], float))
        elif name == "symmetrise":
            P = 0.5 * (P + P.T)
    return x, P


def _consts(est):
    a = est.arrays
    return a["Wm"], a["Wc"], float(est.setup.scale), a["Q"], a["R"]


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def bench_ukf(seconds: float, repeat: int) -> dict:
    """Per 1 ms sample of the bundled estimator: the C sample (``est.c``, as the controller calls it) against
    the numba kernels doing the same sample, each from the recorded state before it."""
    samples = record_ukf_samples("mpc_ukf_switched_12bit", [], seconds)
    est = samples[0]["est"]
    consts = _consts(est)
    ops = [kernel_ops(sm) for sm in samples]
    worst = 0.0
    for sm, op in zip(samples, ops, strict=True):
        xn, Pn = run_numba(consts, op, *sm["before"])
        worst = max(worst, _rel(sm["after"][0], xn), _rel(sm["after"][1], Pn))

    def time_c(sm, _op):
        if sm["prev_j"] < 0:
            est.reset()  # the C's own last sample: the first of a pass starts from none
        est.x, est.P = sm["before"]
        est._last_j = sm["prev_j"]
        est.update(sm["j"], sm["y"], sm["u"], sm["ys"], sm["tick0"])

    def time_n(sm, op):
        run_numba(consts, op, *sm["before"])

    passes = {"c": [], "numba": []}
    for _ in range(repeat):
        for impl, fn in (("c", time_c), ("numba", time_n)):
            t = np.empty(len(samples))
            for i, (sm, op) in enumerate(zip(samples, ops, strict=True)):
                t0 = time.perf_counter()
                fn(sm, op)
                t[i] = time.perf_counter() - t0
            passes[impl].append(_stats(t))
    return {
        "n_samples": len(samples),
        "max_rel_diff": worst,
        "c": _median_passes(passes["c"]),
        "numba": _median_passes(passes["numba"]),
    }


def record_golden(path: Path, seconds: float = 0.6, per_variant: int = 40) -> None:
    """A stratified subset of UKF samples per configuration: the kernel calls, the state before, and the numba
    kernels' state after (``tests/controller/test_clib.py`` runs the C kernels on them)."""
    out: dict[str, np.ndarray] = {}
    n = 0
    for variant, (scenario, overrides) in UKF_VARIANTS.items():
        samples = record_ukf_samples(scenario, overrides, seconds)
        pick = sorted(set(range(4)) | set(np.linspace(4, len(samples) - 1, per_variant).astype(int).tolist()))
        for i in pick:  # start-up, then spread over the run (moves and standstill)
            sm = samples[i]
            op = kernel_ops(sm)
            xn, Pn = run_numba(_consts(sm["est"]), op, *sm["before"])
            Wm, Wc, scale, Q, R = _consts(sm["est"])
            rec = {"variant": np.array(variant), "sample": np.array(i), "x0": sm["before"][0], "P0": sm["before"][1]}
            rec.update(x1=xn, P1=Pn, Wm=Wm, Wc=Wc, scale=np.array(scale), Q=Q, R=R)
            rec["ops"] = np.array(json.dumps([name for name, _ in op]))
            for k, (_name, args) in enumerate(op):
                for m, v in enumerate(args):
                    rec[f"op{k}_{m}"] = np.asarray(v, float)
            for key, v in rec.items():
                out[f"{n}/{key}"] = v
            n += 1
    out["n"] = np.array(n)
    np.savez_compressed(path, **out)
    print(f"wrote {path}: {n} samples")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=1.5)
    ap.add_argument("--record", type=Path, help="write the UKF golden calls here and stop")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    if a.record:
        record_golden(a.record)
        return 0
    out = {"mpc": bench_mpc(_mpc_instances(a.seconds), a.repeat), "estimator": bench_ukf(a.seconds, a.repeat)}
    for name, r in out["mpc"].items():
        print(f"{name:16s} n={r['n']:5d} agree={r['agree']:5d}  C p50/p99/max {r['c']['p50_us']:7.1f} "
              f"{r['c']['p99_us']:7.1f} {r['c']['max_us']:7.1f} us   numba {r['numba']['p50_us']:7.1f} "
              f"{r['numba']['p99_us']:7.1f} {r['numba']['max_us']:7.1f} us")  # fmt: skip
    e = out["estimator"]
    print(f"{'estimator':16s} n={e['n_samples']:5d} max rel diff {e['max_rel_diff']:.1e}  C p50/p99/max "
          f"{e['c']['p50_us']:7.1f} {e['c']['p99_us']:7.1f} {e['c']['max_us']:7.1f} us   numba "
          f"{e['numba']['p50_us']:7.1f} {e['numba']['p99_us']:7.1f} {e['numba']['max_us']:7.1f} us")  # fmt: skip
    if a.json:
        a.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
