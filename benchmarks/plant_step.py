"""Cost of one 0.2 ms plant step: fmpy convenience calls vs raw C calls vs the master.

python benchmarks/plant_step.py
"""

import json

from cosim.bench.suite import bench_plant_step

if __name__ == "__main__":
    print(json.dumps(bench_plant_step(), indent=2))
