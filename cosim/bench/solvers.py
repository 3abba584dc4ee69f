"""``cosim bench``'s solver sections: the MIQP per installed solver, the DAQP peer, the tail breakdown."""

from __future__ import annotations

import numpy as np

from .timing import stats, time_calls

__all__ = ["tail_breakdown", "bench_daqp", "bench_miqp"]


def tail_breakdown(times, results) -> dict:
    """Where the slowest 1 % of instances differ from the rest: candidates solved and B&B nodes."""
    t = np.asarray(times)
    n_qp = np.array([r.n_qp for r, _ in results], float)
    nodes = np.array([n for _, n in results], float)
    slow = t >= np.percentile(t, 99)
    return {
        "slowest_1pct_n": int(slow.sum()),
        "time_us_slowest": float(t[slow].mean() * 1e6),
        "time_us_rest": float(t[~slow].mean() * 1e6),
        "n_qp_slowest": float(n_qp[slow].mean()),
        "n_qp_rest": float(n_qp[~slow].mean()),
        "nodes_slowest": float(nodes[slow].mean()),
        "nodes_rest": float(nodes[~slow].mean()),
        "us_per_qp_slowest": float((t[slow] / np.maximum(n_qp[slow], 1)).mean() * 1e6),
        "us_per_qp_rest": float((t[~slow] / np.maximum(n_qp[~slow], 1)).mean() * 1e6),
    }


def bench_daqp(data, calls, expected, Ns: int, repeat: int):
    """DAQP's MIQP (:mod:`cosim.bench.daqp`, two motors on one amplifier, in the paper's sigma) on recorded calls:
    its solve times and agreement with fast."""
    from .daqp import DaqpMiqp

    m = DaqpMiqp(data.N, Ns)
    probs = []
    for k, f, _c0, _c, _up, _seqs, last in calls:  # last: the pattern; sigma = 1 - pattern
        probs.append(m.build(data.H[k], f, data.lb[k], data.ub[k], -data.u_star_stack[k], 1 - last))
    passes, agree = [], 0
    for r in range(repeat):
        times = np.empty(len(probs))
        for i, p in enumerate(probs):
            sig, times[i], _ = m.solve(*p)
            if r == 0:
                seqs = calls[i][5]
                if seqs is None:  # the full set, not built: its row r is the pattern number r
                    seqs = data.opts.topology.sequence(expected[i].seq_index, data.N)[None, :]
                    row = 0
                else:
                    row = expected[i].seq_index
                agree += bool(expected[i].seq_index >= 0 and (1 - seqs[row] == sig).all())
        passes.append(stats(times))
    merged = {k: float(np.median([p[k] for p in passes])) for k in ("p50_us", "p99_us", "max_us")}
    merged["n"] = len(probs)
    return merged, agree / len(probs)


def bench_miqp(data, calls, expected) -> dict:
    """Per-solve time of the scaled MIQP (:mod:`controller.miqp`) for each installed solver, and agreement."""
    import cvxpy as cp

    from controller.backends import CvxpyMiqpBackend
    from controller.miqp import MIQP_SOLVERS

    out = {}
    for solver in MIQP_SOLVERS:
        if solver not in cp.installed_solvers():
            out[solver] = {"installed": False}
            continue
        be = CvxpyMiqpBackend(data, solver)
        be.solve(*calls[0])  # CVXPY's compilation of the problem, once
        st, res = time_calls(be.solve, calls, 1)
        st["installed"] = True
        pairs = zip(res, expected, strict=True)
        st["agrees_with_fast"] = all(
            a.seq_index == b.seq_index and abs(a.cost - b.cost) <= 1e-9 * abs(b.cost) for a, b in pairs
        )
        out[solver] = st
    return out
