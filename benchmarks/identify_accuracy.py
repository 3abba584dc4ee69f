"""Identification on plants the project does not ship: estimates against the truth, per draw.

Draws payload 0-0.3 kg, Coulomb friction 0.003-0.03 N m per motor, stiffness +-10 % and an encoder zero
offset inside one code, on 12-bit encoders, identifies each plant with the default experiments and prints
a Markdown table (the docs' commissioning page holds its output):

    python benchmarks/identify_accuracy.py --draws 10 --seed 7

Targets: each Coulomb friction within 10 %, payload within 0.02 kg, each stiffness within 5 %.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

import cosim

TARGETS = {"F_c1": ("rel", 0.10), "F_c2": ("rel", 0.10), "M_L": ("abs", 0.02), "k1": ("rel", 0.05), "k2": ("rel", 0.05)}


def draws(n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        out.append({
            "M_L": float(rng.uniform(0.0, 0.3)),
            "F_c1": float(rng.uniform(0.003, 0.03)),
            "F_c2": float(rng.uniform(0.003, 0.03)),
            "k1": 2.0e4 * float(rng.uniform(0.9, 1.1)),
            "k2": 1.2e4 * float(rng.uniform(0.9, 1.1)),
            "zero_offset_rad": float(rng.uniform(0.0, 2 * math.pi / 4096)),
        })  # fmt: skip
    return out


def error(name: str, est: float, true: float) -> tuple[float, bool]:
    kind, tol = TARGETS[name]
    e = est - true if kind == "abs" else est / true - 1.0
    return e, abs(e) <= tol


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=10)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--scenario", default="scenarios/mpc_ukf_switched_12bit.yaml")
    args = ap.parse_args(argv)
    rows, ok_draws, walls = [], 0, []
    for i, d in enumerate(draws(args.draws, args.seed)):
        plant = {f"plant.parameters.{k}": v for k, v in d.items() if k != "zero_offset_rad"}
        t0 = time.perf_counter()
        ident = cosim.identify(args.scenario, set={**plant, "sensors.zero_offset_rad": d["zero_offset_rad"]})
        walls.append(time.perf_counter() - t0)
        cells, ok = [], True
        for name in TARGETS:
            e, good = error(name, ident.parameters[name], d[name])
            ok &= good
            cells.append(f"{ident.parameters[name]:.4g} ({e * 1e3:+.1f} g)" if name == "M_L"
                         else f"{ident.parameters[name]:.4g} ({100 * e:+.2f} %)")  # fmt: skip
        ok_draws += ok
        truth = f"{d['F_c1']:.4f}, {d['F_c2']:.4f}, {d['M_L']:.3f}, {d['k1']:.0f}, {d['k2']:.0f}"
        rows.append(f"| {i} | {truth} | " + " | ".join(cells) + f" | {ident.status} | {'yes' if ok else 'NO'} |")
        print(f"draw {i}: {'within' if ok else 'OUTSIDE'} the targets ({walls[-1]:.1f} s)", file=sys.stderr)
    print(
        "| draw | truth: F_c1, F_c2 [N m], M_L [kg], k1, k2 [N m/rad] | F_c1 | F_c2 | M_L | k1 | k2 | verdict "
        "| within targets |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print(
        f"\n{ok_draws} of {args.draws} draws within every target; identification wall time per plant: median "
        f"{np.median(walls):.1f} s, max {max(walls):.1f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
