"""What ``cosim identify`` writes: ``identified.yaml`` (an overlay), ``summary.json``, ``report.md`` and
``report.html`` (estimates, 95 % intervals, correlations, residuals, figures of measured against simulated)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..results.atomic import write_bytes, write_text
from ..scenario_identify import BREAKAWAY
from .run import RESOLUTION_FLOOR, Identification

__all__ = ["summary", "write_outputs", "markdown", "figures"]


def _unit(name: str) -> str:
    """The model's unit of a parameter, written as the docs write it (``N m/rad``; a ratio has none)."""
    from controller.model import ScaraParams

    u = ScaraParams.unit(name)
    return "" if u == "1" else u.replace(".", " ")


def summary(ident: Identification) -> dict:
    """``summary.json``: the verdict, every estimate with its interval, the residuals and the timings."""
    scn, r = ident.scenario, ident.result
    src = scn.source()
    out = {
        "kind": "identify",
        "name": f"{scn.name}.identify",
        "scenario": scn.name,
        "source": {"file": src.get("file"), "overrides": src.get("overrides") or {}},
        "status": ident.status,
        "exit_code": ident.exit_code,
        "error": ident.error,
        "poorly_identified": ident.poor,
        "tolerance": scn.identify.tolerance,
        "plant": {"fmu": scn.plant.fmu, "fmu_sha256": ident.fmu_sha256},
        "encoder_resolution_rad": scn.sensors.resolution,
        "experiments": [{"name": d.name, "samples": int(len(d.y)), "error": d.error} for d in ident.data],
        "timing": {"experiments_s": ident.experiments_s, "wall_s": ident.wall_s},
    }
    if r is not None:
        out["parameters"] = {
            n: {
                "estimate": r.estimate[n],
                "sigma": r.sigma[n],
                "interval95": list(r.interval[n]),
                "nominal": r.nominal[n],
                "unit": _unit(n),
                "well_identified": n not in ident.poor,
            }
            for n in r.names
        }
        out["correlation"] = {"names": r.names, "matrix": np.round(r.correlation, 4).tolist()}
        out["residual_rms"] = r.residual_rms
        out["fit"] = {"evaluations": r.evaluations, "seconds": r.seconds, "message": r.status,
                      "autocorrelation_time": r.autocorrelation_time}  # fmt: skip
        out["timing"]["fit_s"] = r.seconds
    b = ident.breakaway
    if b is not None:
        out["breakaway"] = {
            "F_s": [{"motor": m + 1, "estimate": f, "interval": list(iv), "unit": "N m"}
                    for m, (f, iv) in enumerate(zip(b.F_s, b.interval, strict=True))],  # fmt: skip
            "ramps": b.ramps,
            "notes": b.notes,
        }
        if r is not None:
            out["parameters"]["stiction_ratio"] = {
                "estimate": ident.parameters.get("stiction_ratio", b.stiction_ratio),
                "sigma": None,
                "interval95": list(b.ratio_interval),
                "bracket": True,  # from the breakaway ramps: bounds, not a 95 % interval
                "nominal": b.ratio_nominal,
                "unit": "",
                "well_identified": "stiction_ratio" not in ident.poor,
            }
    return out


def _g(v: float) -> str:
    return f"{v:.4g}"


def markdown(s: dict, figure_links: dict[str, str] | None = None) -> str:
    lines = [f"# Identification of {s['scenario']}", ""]
    lines.append(f"**{s['status']}**" + (f": {', '.join(s['poorly_identified'])}" if s["poorly_identified"] else ""))
    if s["error"]:
        lines.append(f"Aborted: {s['error']}")
    lines += ["", f"Plant `{s['plant']['fmu']}` (sha256 {s['plant']['fmu_sha256'][:12]}), encoder code "
              f"{s['encoder_resolution_rad'] * 1e3:.4g} mrad; experiments {s['timing']['experiments_s']:.1f} s, "
              f"whole identification {s['timing']['wall_s']:.1f} s wall.", ""]  # fmt: skip
    if "parameters" not in s:
        return "\n".join(lines) + "\n"
    tol = s["tolerance"]
    lines += ["## Estimates", "",
              f"A parameter is well identified when half its 95 % interval is within {tol:.0%} of its estimate "
              "(of " + ", ".join(f"{v:g} for {k}" for k, v in RESOLUTION_FLOOR.items()) + " where the estimate is "
              "smaller).", "",
              "| parameter | estimate | 95 % interval | +- % | nominal | unit | verdict |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
    for n, p in s["parameters"].items():
        lo, hi = p["interval95"]
        rel = 100 * 0.5 * (hi - lo) / abs(p["estimate"]) if p["estimate"] else float("inf")
        verdict = "PASS" if p["well_identified"] else "FAIL"
        mark = " (bracket)" if p.get("bracket") else ""
        lines.append(f"| {n} | {_g(p['estimate'])} | [{_g(lo)}, {_g(hi)}]{mark} | {rel:.2g} | {_g(p['nominal'])} | "
                     f"{p['unit']} | {verdict} |")  # fmt: skip
    names = s["correlation"]["names"]
    lines += ["", "## Correlations of the estimates", "", "| | " + " | ".join(names) + " |",
              "|---|" + "---|" * len(names)]  # fmt: skip
    for n, row in zip(names, s["correlation"]["matrix"], strict=True):
        lines.append(f"| {n} | " + " | ".join(f"{v:+.2f}" for v in row) + " |")
    lines += ["", "## Fit residual per experiment", "",
              "RMS of the measured minus the simulated loop: motor angles in encoder counts, commands in V "
              "(averaged over 2 ms).", "",
              "| experiment | angles, estimate | angles, nominal | commands, estimate | commands, nominal |",
              "|---|---|---|---|---|"]  # fmt: skip
    for name, r in s["residual_rms"].items():
        e, m = r["estimate"], r["nominal"]
        lines.append(f"| {name} | {e['y_counts']:.3g} | {m['y_counts']:.3g} | {e['u_V']:.3g} | {m['u_V']:.3g} |")
    if "breakaway" in s:
        lines += ["", "## Stiction, from the breakaway ramps", "",
                  "Each motor in turn, at standstill: a coarse geometric ramp, then a slow linear one in each "
                  "direction, each stopped at the first encoder code. The command just before the code moved "
                  "bounds the stiction from above; the time the identified model takes to move one code after "
                  "breaking away bounds it from below. A bracket, not a 95 % interval.", "",
                  "| motor | F_s [N m] | bracket [N m] |", "|---|---|---|"]  # fmt: skip
        for f in s["breakaway"]["F_s"]:
            lo, hi = f["interval"]
            lines.append(f"| {f['motor']} | {_g(f['estimate'])} | [{_g(lo)}, {_g(hi)}] |")
        lines += ["", "| motor | ramp | detected at | command | one code takes |", "|---|---|---|---|---|"]
        for r in s["breakaway"]["ramps"]:
            ramp = f"{r['kind']} {'+' if r['sign'] > 0 else '-'}"
            if r.get("detected_s") is None:
                lines.append(f"| {r['motor']} | {ramp} | not moved | | |")
                continue
            one = r.get("one_code_s")
            one = f"{one * 1e3:.3g} ms" if one is not None and np.isfinite(one) else ""
            lines.append(f"| {r['motor']} | {ramp} | {r['detected_s']:.4f} s | {r['u_V'] * 1e3:.4g} mV | {one} |")
        lines += ["", *[f"Note: {n}" for n in s["breakaway"]["notes"]]]
    f = s["fit"]
    lines += ["", f"Fit: {f['evaluations']} simulations of every experiment in {f['seconds']:.1f} s; "
              f"residual autocorrelation time {f['autocorrelation_time']:.3g} samples (the intervals are widened "
              "by its square root).", ""]  # fmt: skip
    lines += ["Use it: `cosim run SCENARIO.yaml --overlay identified.yaml`.", ""]
    for name, link in (figure_links or {}).items():
        lines += [f"![{name}]({link})", ""]
    return "\n".join(lines)


def figures(ident: Identification) -> dict[str, bytes]:
    """Per experiment: measured and simulated encoder counts and commands, at the nominal model and the estimate."""
    from controller.ukf_model import process_model

    from ..results.figures import plt_module, to_png
    from .fit import averaged, simulate

    if ident.result is None:
        return {}
    from ..runner import nominal_params
    from .run import experiments_for

    scn = ident.scenario
    file = scn.source().get("file") or "<scenario>"
    nominal = nominal_params(scn, file)
    p_est = process_model(nominal.replace(**ident.parameters), friction="karnopp")
    p_nom = process_model(nominal, friction="karnopp")
    plt = plt_module()
    out = {}
    ramps = next((d for d in ident.data if d.name == BREAKAWAY), None)
    if ramps is not None:
        out[f"identify_{BREAKAWAY}"] = _breakaway_figure(plt, ramps, scn)
    for e in ident.experiments or experiments_for(scn, ident.data, file):
        y_est, u_est, _ = simulate(p_est, e, scn.identify.sub_steps)
        y_nom, u_nom, _ = simulate(p_nom, e, scn.identify.sub_steps)
        t = np.arange(e.n) * e.dt
        fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
        ref = e.lti.reference.theta_m[np.minimum(np.arange(e.n), len(e.lti.reference.theta_m) - 1)]
        for m in range(2):
            ax = axes[0, m]
            ax.plot(t, (e.y[:, m] - ref[:, m]) / e.q, lw=0.8, label="measured")
            ax.plot(t, (y_est[:, m] - ref[:, m]) / e.q, lw=0.8, label="model, identified")
            ax.plot(t, (y_nom[:, m] - ref[:, m]) / e.q, lw=0.6, alpha=0.6, label="model, nominal")
            ax.set_ylabel("encoder - reference [counts]")
            ax.set_title(f"motor {m + 1}", fontsize=9)
            ax.legend(fontsize=7)
            ax = axes[1, m]
            ax.plot(t, averaged(e.u, e.dt)[:, m], lw=0.8, label="measured")
            ax.plot(t, averaged(u_est, e.dt)[:, m], lw=0.8, label="model, identified")
            ax.set_ylabel("command, 2 ms mean [V]")
            ax.set_xlabel("t [s]")
        fig.suptitle(f"experiment {e.name}: measured against the simulated loop")
        fig.tight_layout()
        out[f"identify_{e.name}"] = to_png(fig)
    return out


def _breakaway_figure(plt, d, scn) -> bytes:
    """Per motor: its command and how many codes its encoder moved, over the breakaway experiment."""
    from ..results.figures import to_png

    K = d.y.shape[1]
    qs = scn.sensors.resolutions(K)
    t = np.arange(d.n) * d.dt
    fig, axes = plt.subplots(K, 1, figsize=(11, 2.6 * K), sharex=True, squeeze=False)
    for m in range(K):
        ax = axes[m, 0]
        ax.plot(t, d.u[:, m] * 1e3, lw=0.8, color="C0")
        ax.set_ylabel(f"u{m + 1} [mV]", color="C0")
        tw = ax.twinx()
        tw.step(t, (d.y[:, m] - d.y[0, m]) / qs[m], lw=0.8, color="C1", where="post")
        tw.set_ylabel("encoder moved [codes]", color="C1")
        ax.set_title(f"motor {m + 1}", fontsize=9)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle("breakaway: torque ramps at standstill, each stopped at the first code")
    fig.tight_layout()
    return to_png(fig)


def write_outputs(ident: Identification, out: Path, figs: bool = True) -> dict:
    """Write every output into ``out`` (the raw data are written by the experiments' end); the summary."""
    import yaml

    from ..results.report import markdown_to_html

    out.mkdir(parents=True, exist_ok=True)
    s = summary(ident)
    if ident.result is not None:
        header = (f"# The controller's model identified on {s['plant']['fmu']} ({s['status']}).\n"
                  f"# Use: cosim run SCENARIO.yaml --overlay identified.yaml\n")  # fmt: skip
        write_text(out / "identified.yaml", header + yaml.safe_dump(ident.overlay(), sort_keys=False))
    pngs = figures(ident) if figs else {}
    links = {}
    if pngs:
        (out / "figures").mkdir(exist_ok=True)
        for name, png in pngs.items():
            write_bytes(out / "figures" / f"{name}.png", png)
            links[name] = f"figures/{name}.png"
    write_text(out / "report.md", markdown(s, links))
    write_text(out / "report.html", markdown_to_html(markdown(s), pngs, f"identification of {s['scenario']}"))
    write_text(out / "summary.json", json.dumps(s, indent=2) + "\n")
    return s
