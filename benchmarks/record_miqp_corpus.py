"""Record the MIQP instance corpus (``tests/data/miqp_corpus.npz``) once.

    python benchmarks/record_miqp_corpus.py [--out tests/data/miqp_corpus.npz]

Closed-loop runs of ``mpc_fullstate_switched`` (+-10 V) and
``mpc_fullstate_switched_tight`` (+-1.5 V, bounds active) with the ``fast``
backend, for ``Ns`` in 0, 1, 3, 10 (N = 10). From each run: the first 10
samples (start-up: costs ~1e-10, commands ~1e-3 V), samples in the two
standstill windows, samples during the moves, and, in the tight runs,
samples with an input at its bound in the optimal plan. Every instance
stores what a solver needs (``H, f, const, lb, ub, zfix, last_sigma``) and
the exact answer, checked at recording time by two independent exact
paths: the compiled enumeration over all of ``S`` and the CVXPY
enumeration (one CLARABEL QP per sequence).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

PER_CLASS = 10


def _classify(k, t, z, lb, ub):
    if k < 10:
        return "startup"
    at_bound = np.any(np.isclose(z, lb, atol=1e-9, rtol=0) | np.isclose(z, ub, atol=1e-9, rtol=0))
    if at_bound:
        return "bound"
    if 0.9 <= t <= 1.4 or 2.3 <= t <= 2.8:
        return "standstill"
    return "move"


def record(out: Path, seconds: float = 3.0) -> None:
    from controller.backends import CvxpyEnumBackend
    from controller.qp import solve_sequences
    from cosim.bench.suite import _record_instances

    rng = np.random.default_rng(20261215)
    rows: dict[str, list] = {
        k: [] for k in ("H", "f", "const", "lb", "ub", "zfix", "last_sigma", "Ns", "row", "cost", "label", "source")
    }
    t0 = time.perf_counter()
    for scenario in ("mpc_fullstate_switched", "mpc_fullstate_switched_tight"):
        for Ns in (0, 1, 3, 10):
            path = ROOT / "scenarios" / f"{scenario}.yaml"
            ctx, calls, _ = _record_instances(path, seconds, [f"controller.mpc.Ns={Ns}"])
            d = ctx.controller.data
            enum = CvxpyEnumBackend(d, "CLARABEL")
            classes: dict[str, list] = {"startup": [], "bound": [], "standstill": [], "move": []}
            for args in calls:
                k, f, const, c, up, seqs, last = args
                z = np.empty(2 * d.N)
                zfix = -d.u_star_stack[k]
                row, cost, _, st = solve_sequences(d.H[k], f, const, d.lb[k], d.ub[k], zfix, seqs, True, z)
                classes[_classify(k, k * 1e-3, z, d.lb[k], d.ub[k])].append((args, row, cost))
            picked = [(a, r, c, "startup") for a, r, c in classes["startup"]]
            for name, want in (("bound", PER_CLASS), ("standstill", PER_CLASS), ("move", 2 * PER_CLASS)):
                pool = classes[name]
                take = sorted(rng.choice(len(pool), size=min(want, len(pool)), replace=False)) if pool else []
                picked += [(*pool[i], name) for i in take]
            for args, row, cost, label in picked:
                k, f, const, c, up, seqs, last = args
                ref = enum.solve(*args)
                if ref.seq_index != row or abs(ref.cost - cost) > 1e-7 * max(abs(cost), 1e-300):
                    raise SystemExit(f"{scenario} Ns={Ns} k={k}: enumerations disagree ({row} vs {ref.seq_index})")
                for key, v in (
                    ("H", d.H[k]),
                    ("f", f),
                    ("const", const),
                    ("lb", d.lb[k]),
                    ("ub", d.ub[k]),
                    ("zfix", -d.u_star_stack[k]),
                    ("last_sigma", last),
                    ("Ns", Ns),
                    ("row", row),
                    ("cost", cost),
                    ("label", label),
                    ("source", f"{scenario}:Ns={Ns}:k={k}"),
                ):
                    rows[key].append(v)
            print(f"{scenario} Ns={Ns}: {len(picked)} instances ({time.perf_counter() - t0:.0f} s)", flush=True)
    arrays = {k: np.array(v) for k, v in rows.items()}
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out, N=10, **arrays)
    labels, counts = np.unique(arrays["label"], return_counts=True)
    print(
        f"wrote {out}: {len(arrays['row'])} instances; "
        + ", ".join(f"{a} {b}" for a, b in zip(labels, counts, strict=True))
    )


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "tests" / "data" / "miqp_corpus.npz")
    ap.add_argument("--seconds", type=float, default=3.0)
    a = ap.parse_args()
    record(a.out, a.seconds)
