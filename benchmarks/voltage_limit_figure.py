"""Figure and table of ``scenarios/voltage_limit_sweep.yaml``: mean error against the amplifier limit, per Ns.

    python benchmarks/voltage_limit_figure.py results/voltage_limit [--out docs/figures/voltage_limit.png]

Prints a Markdown table (mean absolute error in 1e-7 m, and the fraction of
controller samples with an input at the limit) and writes the figure.
"""

from __future__ import annotations

from sweep_figure import pyplot, read_sweep, save


def main() -> int:
    a, t = read_sweep(__doc__, "voltage_limit.png")
    t["limit_v"] = t["variant"].str.lstrip("u").astype(float)
    ns = "controller.mpc.Ns"
    err = t.pivot_table(index="limit_v", columns=ns, values="abs_error_mean_m") * 1e7
    bound = t.pivot_table(index="limit_v", columns=ns, values="u_at_bound_fraction")
    cols = list(err.columns)
    print("| limit [V] | " + " | ".join(f"Ns = {c}" for c in cols) + " |")
    print("|---|" + "---|" * len(cols))
    for lim in err.index:
        cells = [f"{err.loc[lim, c]:.3g} ({100 * bound.loc[lim, c]:.0f} %)" for c in cols]
        print(f"| +-{lim:g} | " + " | ".join(cells) + " |")

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for c in cols:
        ax.plot(err.index, err[c], marker="o", label=f"Ns = {c}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(list(err.index), [f"{v:g}" for v in err.index])
    ax.set_xlabel("amplifier limit [V] (plant and model)")
    ax.set_ylabel("mean absolute error [1e-7 m]")
    ax.set_title("N = 10, state feedback, 3 s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return save(fig, a.out)


if __name__ == "__main__":
    raise SystemExit(main())
