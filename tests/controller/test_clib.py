"""The controller's C library: the UKF kernels against the numba kernels they replaced (recorded answers, kept
as data: the kernels themselves left the project), its build cache, and no allocation anywhere in it while
controllers run."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from controller import clib
from controller.ukf_fast import CompiledUKF, MerwePoints

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
GOLDEN = ROOT / "tests" / "data" / "ukf_steps.npz"


def _samples():
    with np.load(GOLDEN) as z:
        d = {k: z[k] for k in z.files}
    out = []
    for i in range(int(d["n"])):
        rec = {k.split("/", 1)[1]: v for k, v in d.items() if k.startswith(f"{i}/")}
        ops = json.loads(str(rec["ops"]))
        rec["ops"] = [(name, [rec[k] for k in sorted(rec, key=_arg_order) if k.startswith(f"op{j}_")])
                      for j, name in enumerate(ops)]  # fmt: skip
        out.append(rec)
    return out


def _arg_order(k: str):
    if not k.startswith("op") or "_" not in k:
        return (0, 0)
    j, m = k[2:].split("_")
    return (int(j), int(m))


def _model(p):
    """The recorded samples' process model, a vector in the order the filter once took it (27 entries: the lumped
    inertias, n, k, d, Jm, bm, F_c, K per motor, v_s, the stiction ratio, the friction mode, L, E, where the state
    holds the friction levels and the payload, M_L), as the named struct it takes now."""
    from controller.ukf_model import UkfModel

    m = UkfModel()
    for i, name in enumerate(("a1", "a2", "b", "s", "j")):
        setattr(m.dyn, name, float(p[i]))
    for i, name in enumerate(("n", "k", "d", "Jm", "bm")):
        getattr(m.dyn, name)[:] = p[5 + 2 * i : 7 + 2 * i]
    m.F_c[:] = p[15:17]
    m.dyn.K[:] = p[17:19]
    m.v_s, m.stiction_ratio, m.friction = float(p[19]), float(p[20]), int(p[21])
    m.L, m.E, m.M_L = float(p[22]), float(p[23]), float(p[26])
    m.friction_index, m.payload_index = int(p[24]), int(p[25])
    return m


def _run_c(rec):
    n = len(rec["x0"])
    kf = CompiledUKF(MerwePoints(n, 0.5, 2.0, 0.0), rec["Q"], rec["R"])
    kf.Wm, kf.Wc, kf.scale = rec["Wm"], rec["Wc"], float(rec["scale"])
    kf.lib.ukf_init(kf.work, n, kf.Wm.ctypes.data, kf.Wc.ctypes.data, kf.scale, kf.R.ctypes.data)
    kf.x, kf.P = rec["x0"].copy(), rec["P0"].copy()
    for name, args in rec["ops"]:
        if name == "symmetrise":
            kf.P = 0.5 * (kf.P + kf.P.T)
        elif name == "encoder_steps":
            Qf, p, xs, thm, u, h, ys, q, interval = args
            kf.encoder_steps(Qf, _model(p), xs, thm, u, float(h), ys, float(q), bool(interval))
        elif name == "predict":
            p, xs0, xs1, u, h, n_sub = args
            kf.predict(_model(p), xs0, xs1, u, float(h), int(n_sub))
        elif name == "prime":
            kf.prime()
        elif name == "interval":
            kf.interval(args[0], float(args[1]))
        elif name == "update":
            kf.update(args[0])
    return kf.x, kf.P


def test_ukf_kernels_equal_the_numba_kernels_on_recorded_samples():
    """Four estimator configurations (the bundled 12- and 16-bit ones: encoder rate, interval codes, Karnopp;
    point updates at 1 kHz with the sigmoid; friction-level and payload states), start-up samples and samples
    spread over moves and standstill: the state and covariance after each sample within 1e-12 relative of
    the numba kernels' (``benchmarks/c_against_numba.py --record``). Not bit for bit: the numba kernels took
    their Cholesky factor, 2 x 2 inverse and matrix products from LAPACK and BLAS."""
    recs = _samples()
    variants = {str(r["variant"]) for r in recs}
    assert variants == {"bundled_12bit", "bundled_16bit", "point_sigmoid_1khz", "friction_payload_states"}
    kinds = {name for r in recs for name, _ in r["ops"]}
    assert {"encoder_steps", "predict", "prime", "interval", "update"} <= kinds
    assert {len(r["x0"]) for r in recs} == {10, 13}
    worst = 0.0
    for r in recs:
        x, P = _run_c(r)
        for a, b in ((x, r["x1"]), (P, r["P1"])):
            worst = max(worst, float(np.max(np.abs(a - b)) / np.max(np.abs(b))))
        assert not np.array_equal(r["x0"], r["x1"])  # every sample moves the state
    assert worst <= 1e-12


def test_the_build_is_cached_by_its_sources(tmp_path, monkeypatch):
    """A changed source is a new library; the same sources are found in the cache."""
    monkeypatch.setenv("SCARA_COSIM_CACHE", str(tmp_path / "cache"))
    src = tmp_path / "csrc"
    shutil.copytree(clib.HERE, src)
    monkeypatch.setattr(clib, "HERE", src)
    clib.library.cache_clear()
    try:
        assert not clib.is_built()
        first = clib.library()
        assert clib.is_built() and first.qp_size(2, 10, 2, 16, 0) > 0
        (src / "lti.c").write_text((src / "lti.c").read_text() + "\n/* changed */\n")
        assert not clib.is_built()
    finally:
        clib.library.cache_clear()
    assert len(list((tmp_path / "cache" / "clib").glob("*.so"))) == 1


def _build(src: Path, out: Path, *extra: str) -> Path:
    cc = shutil.which("cc") or shutil.which("gcc")
    subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(out), str(src), *extra], check=True)
    return out


@pytest.mark.skipif(sys.platform != "linux", reason="LD_PRELOAD counter: Linux")
def test_no_allocation_in_the_library(tmp_path):
    """Closed loops of the MPC + UKF (encoder rate, interval codes), the full-set branch and bound and the
    switched LTI run with an allocation counter preloaded that counts every malloc, calloc, realloc and free
    called from the controller's library: none. The counter's positive control: a library that allocates
    is counted, call for call."""
    counter = _build(HERE / "csrc" / "alloc_counter.c", tmp_path / "alloc_counter.so", "-ldl")
    probe = _build(HERE / "csrc" / "alloc_probe.c", tmp_path / "alloc_probe.so")
    script = f"""
import ctypes
from cosim.api import load_scenario, run
counts = {{}}
me = ctypes.CDLL(None)
for name, sets in (("mpc_ukf_switched_12bit", ["duration=0.4"]), ("mpc_fullstate_switched", ["duration=0.2",
        "controller.mpc.Ns=10"]), ("lti_switched_12bit", ["duration=0.2"])):
    before = me.alloc_count()
    r = run(load_scenario("{ROOT}/scenarios/" + name + ".yaml", set=sets + ["options.isolate=false"]))
    assert r.status == "completed", r.error
    counts[name] = me.alloc_count() - before
before = me.alloc_count()
ctypes.CDLL("{probe}").probe_allocates(7)
counts["probe"] = me.alloc_count() - before
print(counts)
"""
    env = dict(os.environ, LD_PRELOAD=str(counter), ALLOC_WATCH="libscara_ctrl,alloc_probe")
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    counts = eval(r.stdout.strip().splitlines()[-1])
    assert counts["probe"] == 14  # 7 mallocs and 7 frees
    assert counts == {"mpc_ukf_switched_12bit": 0, "mpc_fullstate_switched": 0, "lti_switched_12bit": 0, "probe": 14}
