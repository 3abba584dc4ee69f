"""A tour of the Python API: run a scenario, change it, compare, save, and step the controller alone.

python docs/examples/api_tour.py [OUT_DIR]     (from the repository's root; OUT_DIR defaults to results/tour)
"""

import sys
from pathlib import Path

import cosim
from controller.base import Measurement

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/tour")
scenario = "scenarios/lti_switched_12bit.yaml"

# 1. One run, written to a results directory (the same files as `cosim run --out`).
baseline = cosim.run(scenario, set={"duration": 1.5}, out=out / "baseline")
print(f"baseline: {baseline.status}, passed={baseline.passed}")
print(baseline.specs[["name", "value", "limit", "passed", "skipped"]].to_string(index=False))

# 2. A variant in memory: nothing is written unless asked.
finer = cosim.run(scenario, set={"duration": 1.5, "sensors.encoder_bits": 16})
for name in ("abs_error_mean_m", "line_error_max_m"):
    print(f"{name}: 12 bit {baseline.metrics[name]:.3e} m, 16 bit {finer.metrics[name]:.3e} m")
finer.save(out / "16bit")

# 3. The time series is a DataFrame, in SI units.
ts = finer.timeseries
worst = ts.loc[ts["e_abs"].idxmax()]
print(f"{len(ts)} rows at the plant rate; worst e_abs {worst['e_abs']:.3e} m at t = {worst['t']:.4f} s")

# 4. The controller alone, stepped by hand along its own reference.
ctrl = cosim.controller_from_scenario("scenarios/mpc_ukf_switched_12bit.yaml")
ref = ctrl.reference
for j in range(3):
    cmd = ctrl.step(j, Measurement(t=j * ref.dt, y=ref.theta_m[j]))
    print(f"j={j}: u = {cmd.u} V, sigma = {cmd.sigma}, cost = {cmd.info['cost']:.3g}")
print("passed" if baseline.passed else "failed")
