"""A study's outputs, rewritten after every trial: the trials table, ``best.yaml``, the report."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import pandas as pd
import yaml

from ..results.atomic import write_bytes, write_text, write_with

__all__ = ["trials_frame", "write_outputs"]


def trials_frame(spec, study) -> pd.DataFrame:
    """One row per trial of the whole study: number, state, objective, parameters, worst spec per run."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        row = {"number": t.number, "state": t.state.name, "objective": t.value, "passed": t.user_attrs.get("passed")}
        for d in spec.space:
            row[d.key] = t.params.get(d.key)
        row["error"] = t.user_attrs.get("error")
        for i, r in enumerate(t.user_attrs.get("per_run") or []):
            row[f"run{i}.worst_spec"] = r["worst_spec"]
            row[f"run{i}.worst_margin"] = r["worst_margin"]
        row["duration_s"] = t.duration.total_seconds() if t.duration is not None else None
        rows.append(row)
    return pd.DataFrame(rows)


def _best(study):
    from optuna.trial import TrialState

    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    return min(complete, key=lambda t: t.value) if complete else None


def write_outputs(spec, study, out: Path) -> None:
    """Write ``trials.parquet``, ``trials.csv``, ``best.yaml``, ``report.md``, ``report.html``, ``figures/``."""
    table = trials_frame(spec, study)
    _atomic(out / "trials.csv", table.to_csv(index=False))
    frame = table.astype({c: "object" for c in table.columns if table[c].dtype == object})
    write_with(out / "trials.parquet", lambda f: frame.to_parquet(f, index=False))
    best = _best(study)
    if best is not None:
        _atomic(out / "best.yaml", _best_yaml(spec, best))
    figs = _figures(spec, study, out / "figures")
    md = _markdown(spec, study, table, best, {k: f"figures/{k}.png" for k in figs})
    _atomic(out / "report.md", md)
    from ..results.report import markdown_to_html

    _atomic(out / "report.html", markdown_to_html(md, {k: v for k, v in figs.items()}, f"tune {spec.name}"))


def _best_yaml(spec, best) -> str:
    head = (
        f"# best trial {best.number} of study {spec.name!r}: objective {best.value:.6g}, "
        f"{'passes' if best.user_attrs.get('passed') else 'does not pass'} every evaluated spec on "
        f"{spec.n_runs} run(s)\n# the study's --overlay, its set: and the searched keys, so that\n"
        f"#   cosim run {spec.sweep.get('base')} --overlay best.yaml\n# runs the configuration that was scored\n"
    )
    from .sweep import flatten_overrides

    # the study's --overlay first, its own set: next, then the searched keys: the very configuration scored
    values = {k: _plain(v) for k, v in getattr(spec, "overlay", {}).items()}
    values.update({k: _plain(v) for k, v in flatten_overrides(spec.sweep.get("set") or {}).items()})
    values.update({d.key: _plain(d.decode(best.params[d.key])) for d in spec.space})
    return head + yaml.safe_dump(values, sort_keys=False)


def _plain(v):
    return v.item() if hasattr(v, "item") else v


def _atomic(path: Path, text: str) -> None:
    write_text(path, text)


def _figures(spec, study, fig_dir: Path) -> dict[str, bytes]:
    """The optimisation history and the parameter importances (Optuna's matplotlib plots), as PNG."""
    import optuna
    from optuna.trial import TrialState

    from ..results.figures import plt_module, to_png

    plt_module()
    out: dict[str, bytes] = {}
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        return out
    from optuna.visualization import matplotlib as ovm

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Optuna marks its matplotlib plots experimental
        ax = ovm.plot_optimization_history(study)
        if all(t.value > 0 for t in complete):
            ax.set_yscale("log")
        if spec.objective["kind"] == "worst_margin":
            ax.axhline(1.0, color="k", lw=0.8, ls="--", label="margin 1: below it every evaluated spec holds")
            ax.legend(loc="upper right", fontsize=8)
        from matplotlib.ticker import MaxNLocator

        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # trials are counted, never fractional
        out["history"] = to_png(_tidy(ax))
        imp = _importances(study)
        if imp:
            ax = ovm.plot_param_importances(
                study, evaluator=optuna.importance.PedAnovaImportanceEvaluator(), params=list(imp)
            )
            out["importances"] = to_png(_tidy(ax))
    fig_dir.mkdir(parents=True, exist_ok=True)
    for name, png in out.items():
        write_bytes(fig_dir / f"{name}.png", png)
    return out


def _tidy(ax):
    fig = ax.figure
    fig.set_size_inches(8.0, 4.2)
    if ax.get_legend() is not None:
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def _importances(study) -> dict[str, float]:
    """PED-ANOVA importances (no extra package); empty where they are not defined yet."""
    import optuna
    from optuna.trial import TrialState

    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    varied = [k for k in complete[0].params if len({repr(t.params.get(k)) for t in complete}) > 1] if complete else []
    if len(complete) < 4 or not varied:
        return {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            imp = optuna.importance.get_param_importances(
                study, evaluator=optuna.importance.PedAnovaImportanceEvaluator(), params=varied
            )
    except (ValueError, RuntimeError, ZeroDivisionError):
        return {}
    return {k: v for k, v in imp.items() if math.isfinite(v)}


def _markdown(spec, study, table: pd.DataFrame, best, links: dict[str, str]) -> str:
    states = table["state"].value_counts().to_dict() if len(table) else {}
    lines = [
        f"# Tuning study `{spec.name}`",
        "",
        f"Base `{spec.sweep['base']}`, {spec.n_runs} run(s) per trial, objective "
        f"`{spec.objective['kind'] if spec.objective['kind'] != 'metric' else spec.objective}`, "
        f"sampler `{spec.sampler}` (seed {spec.seed}).",
        f"Trials: {len(table)} ({', '.join(f'{v} {k}' for k, v in states.items()) or 'none'}).",
        "",
    ]
    if best is None:
        lines += ["**No trial completed.**", ""]
        errors = table["error"].dropna().unique().tolist() if len(table) else []
        lines += [f"- {e}" for e in errors[:5]]
    else:
        verdict = "PASS" if best.user_attrs.get("passed") else "FAIL"
        lines += [f"## Best trial: {best.number}, objective {best.value:.4g}, {verdict}", ""]
        lines += ["| key | value |", "|---|---|"] + [
            f"| {k} | {v:.6g} |" if isinstance(v, float) else f"| {k} | {v} |" for k, v in best.params.items()
        ]
        lines.append("")
        per_run = best.user_attrs.get("per_run") or []
        if per_run:
            lines += ["| run | labels | worst spec | value / limit |", "|---|---|---|---|"]
            for i, r in enumerate(per_run):
                label = ", ".join(f"{k}={v}" for k, v in (spec.labels[i] if i < len(spec.labels) else {}).items())
                m = "-" if r["worst_margin"] is None else f"{r['worst_margin']:.3f}"
                lines.append(f"| {i} | {label or '-'} | {r['worst_spec']} | {m} |")
            lines.append("")
        imp = _importances(study)
        if imp:
            lines += ["## Parameter importances (PED-ANOVA)", "", "| key | importance |", "|---|---|"]
            lines += [f"| {k} | {v:.3f} |" for k, v in imp.items()] + [""]
    top = table[table["state"] == "COMPLETE"].sort_values("objective").head(10) if len(table) else table
    if len(top):
        cols = ["number", "objective", "passed"] + [d.key for d in spec.space]
        lines += ["## Best 10 trials", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for _, r in top.iterrows():
            lines.append(
                "| " + " | ".join(f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols) + " |"
            )
        lines.append("")
    for name, link in links.items():
        lines += [f"![{name}]({link})", ""]
    return "\n".join(lines)
