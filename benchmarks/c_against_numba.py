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


# ---- UKF -------------------------------------------------------------------------------------------------


class _Recorder:
    """Patches :class:`controller.ukf_fast.CompiledUKF` to record every call with the state before and after."""

    METHODS = ("predict", "prime", "update", "interval", "encoder_steps")

    def __init__(self):
        self.calls = []
        self.sample = -1

    def __enter__(self):
        from controller import ukf, ukf_fast

        self.cls = ukf_fast.CompiledUKF
        self.orig = {m: getattr(self.cls, m) for m in self.METHODS}
        rec = self

        def wrap(name):
            fn = rec.orig[name]

            def call(kf, *args, **kw):
                before = (kf.x.copy(), kf.P.copy())
                fn(kf, *args, **kw)
                rec.calls.append(
                    {
                        "sample": rec.sample,
                        "method": name,
                        "consts": (kf.Wm.copy(), kf.Wc.copy(), float(kf.scale), kf.Q.copy(), kf.R.copy()),
                        "args": [np.array(a, copy=True) if isinstance(a, np.ndarray) else a for a in args],
                        "kw": {k: (np.array(v, copy=True) if isinstance(v, np.ndarray) else v) for k, v in kw.items()},
                        "before": before,
                        "after": (kf.x.copy(), kf.P.copy()),
                    }
                )

            return call

        for m in self.METHODS:
            setattr(self.cls, m, wrap(m))
        self.est_update = ukf.UkfEstimator.update

        def est_update(est, j, meas, u_prev):
            rec.sample = j
            return rec.est_update(est, j, meas, u_prev)

        ukf.UkfEstimator.update = est_update
        return self

    def __exit__(self, *exc):
        from controller import ukf

        for m, fn in self.orig.items():
            setattr(self.cls, m, fn)
        ukf.UkfEstimator.update = self.est_update


def record_ukf_calls(scenario: str, overrides, seconds: float) -> list[dict]:
    from cosim.runner import execute, prepare
    from cosim.scenario_files import load_scenario

    scn, base = load_scenario(
        ROOT / "scenarios" / f"{scenario}.yaml", [f"duration={seconds}", "options.isolate=false", *overrides]
    )
    ctx = prepare(scn, base, scenario)
    with _Recorder() as rec:
        execute(ctx)
    return [c for c in rec.calls if c["sample"] >= 0]


def _numba_call(call, x, P):
    """The numba kernels' answer to one recorded call, on copies of its state before."""
    from numba_kernels import ukf_fast as nf

    Wm, Wc, scale, Q, R = call["consts"]
    a, kw = call["args"], call["kw"]
    m = call["method"]
    sig = np.empty((2 * len(x) + 1, len(x)))
    sig_f = np.empty_like(sig)
    if m == "predict":
        p, xs0, xs1, u, h, n_sub = (kw[k] for k in ("p", "xs0", "xs1", "u", "h", "n_sub")) if kw else a
        nf._predict(x, P, Q, Wm, Wc, scale, p, xs0, xs1, np.asarray(u, float), h, n_sub, sig, sig_f)
    elif m == "prime":
        pass  # sigma points only: the state does not change
    elif m == "update":
        raise RuntimeError("update needs the sigma points of the call before it: replayed in sequence")
    elif m == "interval":
        nf.interval_pair(x, P, np.asarray(a[0], float), a[1])
    elif m == "encoder_steps":
        Qf, p, xs, thm, u, h, ys = a[:7]
        q = a[7] if len(a) > 7 else kw.get("q", 0.0)
        interval = a[8] if len(a) > 8 else kw.get("interval", False)
        nf._encoder_steps(x, P, Qf, R, Wm, Wc, scale, p, xs, thm, u, h, ys, sig, sig_f, q, interval)
    return x, P, sig_f


def replay_numba(calls) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every call replayed on the numba kernels from the recorded state before it (a point update uses
    the sigma points its predict or prime left, as the filter does)."""
    from numba_kernels import ukf_fast as nf

    out, sig_f = [], None
    for call in calls:
        x, P = call["before"][0].copy(), call["before"][1].copy()
        if call["method"] == "update":
            Wm, Wc, _scale, _Q, R = call["consts"]
            nf._update(x, P, R, Wm, Wc, sig_f, np.asarray(call["args"][0], float))
        else:
            x, P, s = _numba_call(call, x, P)
            if call["method"] == "prime":
                s = np.empty((2 * len(x) + 1, len(x)))
                nf._sigma_points(x, P, call["consts"][2], s)
            if call["method"] in ("predict", "prime"):
                sig_f = s
        out.append((x, P))
    return out


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def bench_ukf(seconds: float, repeat: int) -> dict:
    from controller.ukf_fast import CompiledUKF, MerwePoints

    calls = record_ukf_calls("mpc_ukf_switched_12bit", [], seconds)
    ref = replay_numba(calls)
    worst = max(max(_rel(c["after"][0], r[0]), _rel(c["after"][1], r[1])) for c, r in zip(calls, ref, strict=True))
    # timing: per 1 ms sample, the calls it made, each implementation from the recorded state
    from numba_kernels import ukf_fast as nf

    Wm, Wc, scale, Q, R = calls[0]["consts"]
    nz = len(calls[0]["before"][0])
    pts = MerwePoints(nz, 0.5, 2.0, 0.0)
    kf = CompiledUKF(pts, Q, R)
    sig = np.empty((2 * nz + 1, nz))
    sig_f = np.empty_like(sig)
    samples = sorted({c["sample"] for c in calls})
    by_sample = {j: [c for c in calls if c["sample"] == j] for j in samples}

    def run_c(cs):
        for c in cs:
            kf.x, kf.P = c["before"][0].copy(), c["before"][1].copy()
            getattr(kf, c["method"])(*c["args"], **c["kw"])

    def run_n(cs):
        for c in cs:
            x, P = c["before"][0].copy(), c["before"][1].copy()
            m, a = c["method"], c["args"]
            if m == "encoder_steps":
                nf._encoder_steps(x, P, a[0], R, Wm, Wc, scale, *a[1:7], sig, sig_f, a[7], a[8])
            elif m == "prime":
                nf._sigma_points(x, P, scale, sig_f)
            elif m == "interval":
                nf.interval_pair(x, P, np.asarray(a[0], float), a[1])
            elif m == "update":
                nf._update(x, P, R, Wm, Wc, sig_f, np.asarray(a[0], float))

    passes = {"c": [], "numba": []}
    for _ in range(repeat):
        for impl, fn in (("c", run_c), ("numba", run_n)):
            t = np.empty(len(samples))
            for i, j in enumerate(samples):
                cs = by_sample[j]
                t0 = time.perf_counter()
                fn(cs)
                t[i] = time.perf_counter() - t0
            passes[impl].append(_stats(t))
    return {
        "n_samples": len(samples),
        "n_calls": len(calls),
        "max_rel_diff": worst,
        "c": _median_passes(passes["c"]),
        "numba": _median_passes(passes["numba"]),
    }


def record_golden(path: Path, seconds: float = 0.6, per_variant: int = 40) -> None:
    """A stratified subset of UKF calls per configuration, with the numba kernels' state after each."""
    rows: dict[str, list] = {}
    for variant, (scenario, overrides) in UKF_VARIANTS.items():
        calls = record_ukf_calls(scenario, overrides, seconds)
        ref = replay_numba(calls)
        # start-up (the first samples), then spread over the run; a point update keeps its predict
        pick = sorted(set(range(6)) | set(np.linspace(6, len(calls) - 1, per_variant).astype(int).tolist()))
        keep = set()
        for i in pick:
            keep.add(i)
            if calls[i]["method"] == "update":
                keep.add(i - 1)
        for i in sorted(keep):
            c = calls[i]
            rows.setdefault("variant", []).append(variant)
            rows.setdefault("index", []).append(i)
            rows.setdefault("call", []).append(json.dumps({"method": c["method"], "kw": sorted(c["kw"])}))
            payload = {"x0": c["before"][0], "P0": c["before"][1], "x1": ref[i][0], "P1": ref[i][1]}
            Wm, Wc, scale, Q, R = c["consts"]
            payload.update(Wm=Wm, Wc=Wc, scale=np.array(scale), Q=Q, R=R)
            for k, a in enumerate(c["args"]):
                payload[f"a{k}"] = np.asarray(a, float)
            for k, v in c["kw"].items():
                payload[f"k_{k}"] = np.asarray(v, float)
            for k, v in payload.items():
                rows.setdefault(f"{len(rows['variant']) - 1}/{k}", []).append(v)
    flat = {k: (np.array(v) if k in ("variant", "index", "call") else v[0]) for k, v in rows.items()}
    np.savez_compressed(path, **flat)
    print(f"wrote {path}: {len(rows['variant'])} calls")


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
