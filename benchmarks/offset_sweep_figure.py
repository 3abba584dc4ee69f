"""Figure of ``scenarios/offset_sweep_12bit.yaml``: window errors against where the set point falls in a code.

    python benchmarks/offset_sweep_figure.py results/offset_sweep_12bit [--out docs/figures/offset_sweep_12bit.png]

One panel per standstill window (extended, retracted): the worst absolute error in the window for each
variant over the encoder zero offset (in codes), with the 10 um spec.
"""

from __future__ import annotations

import math

from sweep_figure import pyplot, read_sweep, save

Q12 = 2 * math.pi / 4096


def main() -> int:
    a, t = read_sweep(__doc__, "offset_sweep_12bit.png")
    t["offset_code"] = t["sensors.zero_offset_rad"] / Q12

    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True, constrained_layout=True)
    for ax, (spec, title) in zip(axes, (("abs_error_extended", "extended (0.9-1.4 s)"),
                                         ("abs_error_retracted", "retracted (2.3-2.8 s)")), strict=True):  # fmt: skip
        for variant, g in t.groupby("variant", sort=False):
            g = g.sort_values("offset_code")
            ax.plot(g["offset_code"], g[f"spec.{spec}"] * 1e6, marker="o", ms=3, label=variant)
        ax.axhline(10.0, color="k", ls="--", lw=1, label="spec 10 um")
        ax.set_title(f"window error, {title}")
        ax.set_xlabel("encoder zero offset [code]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("max |e_abs| in the window [um]")
    axes[1].legend(fontsize=8)
    return save(fig, a.out)


if __name__ == "__main__":
    raise SystemExit(main())
