"""The ``cosim identify`` sub-command: arguments in, the identification's verdict and exit code out."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register", "CODES"]

CODES = (
    "0  identified: every fitted parameter's 95 % interval within the tolerance (20 %) of its estimate\n"
    "  1  a parameter is poorly identified (named)\n  2  bad input (nothing was run)\n"
    "  3  an experiment was aborted (its data up to the failure are written, with the reason)"
)


def _cmd_identify(args: argparse.Namespace) -> int:
    from . import api

    scn = api.load_scenario(args.scenario, set=args.set, overlay=args.overlay)
    out = Path(args.out) if args.out else api.default_out(scn, suffix=".identify")

    def say(message: str) -> None:
        if not args.quiet:
            print(f"cosim identify: {message}", file=sys.stderr)

    ident = api.identify(scn, out=out, data=args.data, progress=not args.quiet, overwrite=args.overwrite, notify=say)
    stream = sys.stderr if ident.exit_code == 3 else sys.stdout
    print(f"{scn.name}: {ident.status}" + (f" ({', '.join(ident.poor)})" if ident.poor else "")
          + f"  ({ident.wall_s:.1f} s wall)", file=stream)  # fmt: skip
    if ident.result is not None:
        r = ident.result
        for n in r.names:
            lo, hi = r.interval[n]
            half = 0.5 * (hi - lo)
            rel = 100 * half / abs(r.estimate[n]) if r.estimate[n] else float("inf")
            flag = "  poorly identified" if n in ident.poor else ""
            print(f"  {n:<15} {r.estimate[n]:>11.5g}  +- {half:.3g} ({rel:.2g} %)  nominal {r.nominal[n]:.5g}{flag}",
                  file=stream)  # fmt: skip
    b = ident.breakaway
    if b is not None:
        for m, (f, (lo, hi)) in enumerate(zip(b.F_s, b.interval, strict=True)):
            print(f"  {f'F_s{m + 1}':<15} {f:>11.5g}  in [{lo:.5g}, {hi:.5g}]  (breakaway)", file=stream)
        flag = "  poorly identified" if "stiction_ratio" in ident.poor else ""
        lo, hi = b.ratio_interval
        print(f"  {'stiction_ratio':<15} {b.stiction_ratio:>11.5g}  in [{lo:.4g}, {hi:.4g}]  nominal "
              f"{b.ratio_nominal:.5g}{flag}", file=stream)  # fmt: skip
        for note in b.notes:
            print(f"  note: {note}", file=stream)
    if ident.error:
        print(f"  aborted: {ident.error}", file=stream)
    print(f"  results: {out}  (use: cosim run {args.scenario} --overlay {out / 'identified.yaml'})", file=stream)
    return ident.exit_code


def register(sub, add) -> None:
    i = add(
        sub,
        "identify",
        "identify the plant's parameters from the encoders (commissioning); exit 0, or 1 if one is poorly known",
        "Run the scenario's identify experiments on its plant FMU (the switched LTI on the scenario's encoders "
        "and amplifier, an excitation on the command), then fit the controller's model (friction per motor, "
        "payload, stiffness, by default) by simulating that closed loop. Writes identified.yaml (an overlay "
        "for cosim run --overlay), a report with 95 % intervals, summary.json and the raw data "
        "(experiments.npz, which --data fits again without the plant).",
        [
            "cosim identify scenarios/mpc_ukf_switched_12bit.yaml --out results/commissioning",
            "cosim run scenarios/mpc_ukf_switched_12bit.yaml --overlay results/commissioning/identified.yaml",
            "cosim identify scenarios/mpc_ukf_switched_12bit.yaml --data results/commissioning/experiments.npz "
            "--out results/refit",
        ],
    )
    i.add_argument("scenario", metavar="SCENARIO.yaml")
    i.add_argument("--out", metavar="DIR", help="results directory (default results/<name>.identify[+<hash>]/)")
    i.add_argument("--data", metavar="FILE", help="fit an experiments.npz written before, without running the plant")
    i.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a key (repeatable)")
    i.add_argument("--overlay", metavar="FILE", help="a file of dotted-key overrides, applied before --set")
    i.add_argument("--overwrite", action="store_true", help="replace another run's results in --out")
    i.add_argument("--quiet", action="store_true", help="no progress messages")
    i.set_defaults(func=_cmd_identify)
