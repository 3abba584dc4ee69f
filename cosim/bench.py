"""Benchmarks (``cosim bench``, ``benchmarks/``): medians and p99 against a baseline in the same process.

Per-step figures are block means: the time of a block of steps divided by
its length, repeated; the median and p99 are over blocks. Timing every
single 8 us step would measure the timer as much as the step.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["stats", "bench_plant_step"]


def stats(samples_s: np.ndarray) -> dict:
    """``{"p50_us", "p99_us", "max_us", "n"}`` of per-step times given in seconds."""
    a = np.asarray(samples_s, dtype=float) * 1e6
    return {
        "p50_us": float(np.median(a)),
        "p99_us": float(np.percentile(a, 99)),
        "max_us": float(a.max()),
        "n": int(a.size),
    }


class _NullController:
    rate_hz = 1000.0

    def __init__(self):
        from controller.base import Command

        self.cmd = Command(u=np.zeros(2), sigma=None)

    def reset(self):
        pass

    def step(self, j, meas):
        return self.cmd


def bench_plant_step(fmu_path=None, blocks: int = 40, block: int = 500) -> dict:
    """Per 0.2 ms plant step: fmpy's convenience calls, raw C calls, and the master (null controller at 1 kHz)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from fmu_plant.build import builtin_fmu

    from .master import simulate
    from .plant import FmuPlant
    from .sensors import Encoder

    fmu_path = fmu_path or builtin_fmu()
    dt = 2e-4
    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(fmu_path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vin = [vr["u1"], vr["u2"]]
    vout = [vr[n] for n in ("theta1", "theta2", "theta_m1", "theta_m2", "dtheta1", "dtheta2", "dtheta_m1", "dtheta_m2")]
    conv = []
    t = 0.0
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(block):
            fmu.setReal(vin, [0.0, 0.0])
            fmu.doStep(t, dt)
            fmu.getReal(vout)
            t += dt
        conv.append((time.perf_counter() - t0) / block)
    fmu.terminate()
    fmu.freeInstance()

    p = FmuPlant(fmu_path, full_state=True)
    p.instantiate()
    raw = []
    t = 0.0
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(block):
            p.set_inputs(0.0, 0.0)
            p.do_step(t, dt)
            p.read()
            t += dt
        raw.append((time.perf_counter() - t0) / block)
    p.terminate()

    master = []
    enc = Encoder(2 * np.pi / 4096)
    for _ in range(blocks):
        p = FmuPlant(fmu_path)
        p.instantiate()
        rec = simulate(p, _NullController(), enc, block, dt, 5)
        p.terminate()
        master.append(rec.loop_s / (block + 1))
    out = {
        "fmpy_convenience": stats(np.array(conv)),
        "raw_ctypes": stats(np.array(raw)),
        "master": stats(np.array(master)),
    }
    out["ratio_master_over_raw"] = out["master"]["p50_us"] / out["raw_ctypes"]["p50_us"]
    return out
