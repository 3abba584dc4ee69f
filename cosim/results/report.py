"""Reports: figures, Markdown, self-contained HTML, JUnit; for one run or several.

The figures are those an engineer looks at first: the absolute error with
zooms on the spec windows and the spec line (paper Fig. 7a), the line error
(Fig. 7b), and the two amplifier commands with the switching pattern.
"""

from __future__ import annotations

import base64
import html
import io
import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import pandas as pd

__all__ = ["write_report", "write_junit", "markdown", "html_page", "figures", "compare_runs"]

UM = 1e6
MM = 1e3


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _env(t, y, n_max: int = 1500):
    """At most ``2 n_max`` points that draw like all of them: the min and max of each of ``n_max``
    buckets (in time order), so peaks and chatter envelopes survive; short series pass unchanged."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    n = len(t)
    if n <= 2 * n_max:
        return t, y
    per = n // n_max
    m = per * n_max
    yb = y[:m].reshape(n_max, per)
    tb = t[:m].reshape(n_max, per)
    nan = np.isnan(yb)
    i_lo = np.where(nan, np.inf, yb).argmin(axis=1)  # an all-NaN bucket stays a gap
    i_hi = np.where(nan, -np.inf, yb).argmax(axis=1)
    first = np.minimum(i_lo, i_hi)
    second = np.maximum(i_lo, i_hi)
    rows = np.arange(n_max)
    tt = np.stack([tb[rows, first], tb[rows, second]], axis=1).ravel()
    yy = np.stack([yb[rows, first], yb[rows, second]], axis=1).ravel()
    return np.concatenate([tt, t[m:]]), np.concatenate([yy, y[m:]])


def _windows(summary: dict) -> list[tuple[str, list[float], float]]:
    return [(s["name"], s["window"], s["limit"]) for s in summary["specs"] if s["signal"] == "e_abs" and s["window"]]


def figures(runs: list[tuple[str, dict, pd.DataFrame]], parallel: bool = True) -> dict[str, bytes]:
    """PNG figures (name -> bytes) overlaying one or more runs.

    ``parallel``: the largest figure is drawn in a forked process while this one draws the others
    (matplotlib's drawing is single-threaded and took most of a run's reporting time).
    """
    draw = {"abs_error": _abs_error_png, "line_error": _line_error_png, "commands": _commands_png}
    # the two slower ones in children, the quick one here; a child that fails is drawn here instead
    children = {k: _fork_render(draw[k], runs) for k in ("abs_error", "commands")} if parallel else {}
    out = {"line_error": _line_error_png(runs)}
    for k, (pid, fd) in children.items():
        out[k] = _collect_render(pid, fd)
    return {k: out.get(k) or draw[k](runs) for k in ("abs_error", "line_error", "commands")}


def _fork_render(fn, runs) -> tuple[int, int]:
    """Start ``fn(runs)`` in a forked child writing its PNG to a pipe; ``(0, -1)`` if that cannot be done."""
    if not hasattr(os, "fork"):
        return 0, -1
    try:
        r, w = os.pipe()
        pid = os.fork()
    except OSError:
        return 0, -1
    if pid == 0:  # the child: draw, write, leave without running the parent's clean-up
        code = 1
        try:
            os.close(r)
            data = fn(runs)
            with os.fdopen(w, "wb") as fh:
                fh.write(data)
            code = 0
        finally:
            os._exit(code)
    os.close(w)
    return pid, r


def _collect_render(pid: int, fd: int) -> bytes | None:
    if pid <= 0:
        return None
    with os.fdopen(fd, "rb") as fh:
        data = fh.read()
    _, status = os.waitpid(pid, 0)
    return data if status == 0 and data else None  # a failed child: drawn here instead


def _abs_error_png(runs) -> bytes:
    plt = _plt()
    windows = _windows(runs[0][1])
    ncol = max(1, len(windows))

    # absolute error, full run on top, one zoom per spec window below
    # fixed margins, not constrained_layout: the layout solver took most of the rendering time
    fig = plt.figure(figsize=(10, 6.5))
    grid = fig.add_gridspec(2, ncol, left=0.08, right=0.98, top=0.95, bottom=0.08, hspace=0.35, wspace=0.25)
    ax = fig.add_subplot(grid[0, :])
    for label, _, ts in runs:
        ax.plot(*_env(ts["t"], ts["e_abs"] * UM), lw=0.8, label=label)
    for _, (a, b), _lim in windows:
        ax.axvspan(a, b, color="0.9", zorder=0)
    ax.set_yscale("log")
    ax.set_ylim(bottom=1e-3)  # the exact start (e = 0) would stretch the log axis
    ax.set_xlabel("t [s]")
    ax.set_ylabel("absolute error [um]")
    ax.set_title("Absolute error of the load (shaded: spec windows)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    for k, (name, (a, b), lim) in enumerate(windows):
        axz = fig.add_subplot(grid[1, k])
        top = lim * UM
        for label, _, ts in runs:
            m = (ts["t"] >= a) & (ts["t"] <= b)
            axz.plot(*_env(ts["t"][m], ts["e_abs"][m] * UM), lw=0.8, label=label)
            if m.any():
                top = max(top, float(ts["e_abs"][m].max() * UM))
        axz.axhline(lim * UM, color="r", ls="--", lw=1, label=f"spec {lim * UM:g} um")
        axz.set_ylim(0, 1.1 * top)
        axz.set_xlim(a, b)
        axz.set_title(f"zoom: {name} [{a:g}, {b:g}] s")
        axz.set_xlabel("t [s]")
        axz.set_ylabel("absolute error [um]")
        axz.grid(True, alpha=0.3)
    return _png(fig)


def _line_error_png(runs) -> bytes:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 3.5))
    fig.subplots_adjust(left=0.08, right=0.98, top=0.9, bottom=0.15)
    for label, _, ts in runs:
        ax.plot(*_env(ts["t"], ts["e_line"] * MM), lw=0.8, label=label)
    lims = [s["limit"] for s in runs[0][1]["specs"] if s["signal"] == "e_line"]
    for lim in lims:
        ax.axhline(lim * MM, color="r", ls="--", lw=1)
        ax.axhline(-lim * MM, color="r", ls="--", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("line error [mm]")
    peak = max(float(np.nanmax(np.abs(ts["e_line"]))) for _, _, ts in runs) * MM
    ax.set_ylim(-1.2 * max(peak, 1e-6), 1.2 * max(peak, 1e-6))
    ax.set_title(
        f"Line error (spec +-{lims[0] * MM:g} mm, off scale: peak {peak:.3g} mm)"
        if lims and lims[0] * MM > 1.2 * peak
        else "Line error"
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    return _png(fig)


def _commands_png(runs) -> bytes:
    plt = _plt()
    label, summary, ts = runs[0]
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), gridspec_kw={"height_ratios": [3, 3, 1.4]})
    fig.subplots_adjust(left=0.08, right=0.98, top=0.95, bottom=0.07, hspace=0.45)
    axes[0].plot(*_env(ts["t"], ts["u1"]), lw=0.6, label="u1")
    axes[0].plot(*_env(ts["t"], ts["u2"]), lw=0.6, label="u2", alpha=0.8)
    axes[0].set_ylabel("command [V]")
    axes[0].set_title(f"Amplifier commands ({label})")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].grid(True, alpha=0.3)
    t_mid = float(ts["t"].iloc[len(ts) // 3]) if len(ts) else 0.0
    m = (ts["t"] >= t_mid) & (ts["t"] <= t_mid + 0.02)
    axes[1].step(ts["t"][m], ts["u1"][m], where="post", lw=0.9, label="u1")
    axes[1].step(ts["t"][m], ts["u2"][m], where="post", lw=0.9, label="u2")
    axes[1].set_ylabel("command [V]")
    axes[1].set_title(f"zoom: 20 ms from t = {t_mid:.3f} s")
    axes[1].grid(True, alpha=0.3)
    axes[1].legend(loc="upper right", fontsize=8)
    if np.isfinite(ts["sigma"]).any():
        axes[2].step(ts["t"][m], ts["sigma"][m], where="post", color="k", lw=0.9)
        axes[2].set_yticks([0, 1], ["motor 2", "motor 1"])
        axes[2].set_title("served motor (sigma)")
    else:
        axes[2].text(
            0.5, 0.5, "no sharing: both amplifiers active", ha="center", va="center", transform=axes[2].transAxes
        )
        axes[2].set_yticks([])
    axes[2].set_xlabel("t [s]")
    return _png(fig)


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    _plt().close(fig)
    return buf.getvalue()


def _fmt(v, scale=1.0, unit=""):
    return "-" if v is None else f"{v * scale:.4g}{unit}"


def _verdict(s: dict) -> str:
    return "skipped" if s["skipped"] else ("PASS" if s["passed"] else "FAIL")


def _spec_value(s: dict) -> str:
    scale, unit = (UM, " um") if s["limit"] < 1e-4 else (MM, " mm")
    return f"{_fmt(s['value'], scale, unit)} / {_fmt(s['limit'], scale, unit)}"


def markdown(summaries: list[dict], figure_links: dict[str, str] | None = None) -> str:
    """A compact Markdown summary (fits a CI job summary)."""
    lines = []
    if len(summaries) == 1:
        s = summaries[0]
        verdict = "PASSED" if s["passed"] else ("ABORTED" if s["status"] == "aborted" else "FAILED")
        lines += [f"## {s['name']}: {verdict}", ""]
        if s["error"]:
            lines += [f"**Run aborted:** {s['error']}", ""]
        lines += ["| spec | value / limit | verdict |", "|---|---|---|"]
        lines += [f"| {x['name']} | {_spec_value(x)} | {_verdict(x)} |" for x in s["specs"]]
        m, tm = s["metrics"], s["timing"]
        lines += [
            "",
            "| metric | value |",
            "|---|---|",
            f"| mean absolute error | {_fmt(m['abs_error_mean_m'], UM, ' um')} |",
            f"| max line error | {_fmt(m['line_error_max_m'], MM, ' mm')} |",
            f"| sharing violations | {m['sharing_violations']} |",
            f"| switches | {m['switches']} |",
            f"| solver fallbacks | {m['solver_fallbacks']} |",
            *[
                f"| motors moving in {name} (motor 1 / 2) | {100 * f[0]:.0f} % / {100 * f[1]:.0f} % |"
                for name, f in (m.get("motor_moving_fraction") or {}).items()
            ],
            f"| controller step p50 / p99 / max | {tm['controller_step']['p50_us']:.0f} / "
            f"{tm['controller_step']['p99_us']:.0f} / {tm['controller_step']['max_us']:.0f} us |",
            f"| deadline misses | {tm['deadline_misses']} |",
            f"| wall / simulated time | {tm['wall_s']:.2f} s / {tm['sim_s']:.2f} s |",
        ]
    else:
        names = [x["name"] for x in summaries[0]["specs"]]
        lines += [
            "## Comparison",
            "",
            "| run | status | " + " | ".join(names) + " | mean abs error |",
            "|---|---|" + "---|" * len(names) + "---|",
        ]
        for s in summaries:
            by = {x["name"]: x for x in s["specs"]}
            cells = [f"{_spec_value(by[n])} {_verdict(by[n])}" if n in by else "-" for n in names]
            lines.append(
                f"| {s['name']} | {'PASS' if s['passed'] else s['status'].upper() if s['error'] else 'FAIL'}"
                f" | " + " | ".join(cells) + f" | {_fmt(s['metrics']['abs_error_mean_m'], UM, ' um')} |"
            )
    if figure_links:
        lines += [""] + [f"![{k}]({v})" for k, v in figure_links.items()]
    return "\n".join(lines) + "\n"


def html_page(summaries: list[dict], figs: dict[str, bytes]) -> str:
    """A self-contained HTML page (figures embedded)."""
    title = summaries[0]["name"] if len(summaries) == 1 else "comparison"
    return markdown_to_html(markdown(summaries), figs, title)


def markdown_to_html(md: str, figs: dict[str, bytes], title: str) -> str:
    """The project's Markdown reports (headings, paragraphs, tables) as one self-contained page."""
    import re

    body = []
    in_table = False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if set("".join(cells)) <= set("-"):
                continue
            if not in_table:
                body.append("<table>")
                in_table = True
                tag = "th"
            else:
                tag = "td"
            row = "".join(f"<{tag} class='{_cls(c)}'>{html.escape(c)}</{tag}>" for c in cells)
            body.append(f"<tr>{row}</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        heading = re.match(r"^(#{1,3}) (.*)", line)
        if heading:
            level = len(heading.group(1))
            body.append(f"<h{level}>{html.escape(heading.group(2))}</h{level}>")
        elif line.startswith("!["):
            continue  # figure links: the figures are embedded below
        elif line.strip():
            text = re.sub(r"[*][*](.*?)[*][*]", r"<b>\1</b>", html.escape(line))
            body.append(f"<p>{text}</p>")
    if in_table:
        body.append("</table>")
    for name, png in figs.items():
        data = base64.b64encode(png).decode()
        body.append(f"<h3>{html.escape(name)}</h3><img alt='{name}' src='data:image/png;base64,{data}'/>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse;"
        "margin:1em 0}td,th{border:1px solid #ccc;padding:4px 8px}.PASS{background:#dfd}.FAIL{background:#fdd}"
        "img{max-width:100%}"
    )
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title><style>{style}</style>"
        f"</head><body>{''.join(body)}</body></html>\n"
    )


def _cls(cell: str) -> str:
    return "PASS" if cell.endswith("PASS") else ("FAIL" if cell.endswith("FAIL") else "")


def write_figures(out_dir: Path, summary: dict, ts: pd.DataFrame) -> dict[str, bytes]:
    """Render and write ``figures/*.png`` of one run; returns them for the HTML report."""
    figs = figures([(summary["name"], summary, ts)]) if len(ts) else {}
    (out_dir / "figures").mkdir(exist_ok=True)
    for name, png in figs.items():
        (out_dir / "figures" / f"{name}.png").write_bytes(png)
    return figs


def ensure_figures(run_dir: Path) -> bool:
    """Render a run's figures if they are missing (and its reports with them). True if it rendered."""
    from .files import load_run

    run_dir = Path(run_dir)
    if any((run_dir / "figures").glob("*.png")):
        return False
    summary, ts = load_run(run_dir)
    if not len(ts):
        return False
    write_report(run_dir, summary, ts, write_figures(run_dir, summary, ts))
    return True


def write_report(out_dir: Path, summary: dict, ts: pd.DataFrame, figs: dict[str, bytes] | None = None) -> None:
    """``figures/*.png`` (unless given, already written), ``report.md`` and ``report.html`` of one run."""
    if figs is None:
        figs = write_figures(out_dir, summary, ts)
    links = {k: f"figures/{k}.png" for k in figs}
    (out_dir / "report.md").write_text(markdown([summary], links))
    (out_dir / "report.html").write_text(html_page([summary], figs))


def compare_runs(run_dirs: list[Path], fmt: str = "md", figures_dir: Path | None = None) -> str:
    """The report of one run, or the comparison of several, as Markdown or HTML text.

    With ``figures_dir`` the (overlaid) figures are also written there as PNG files.
    """
    from .files import load_run

    runs = []
    for d in run_dirs:
        summary, ts = load_run(d)
        runs.append((summary["name"], summary, ts))
    summaries = [r[1] for r in runs]
    figs = figures(runs) if fmt == "html" or figures_dir else {}
    if figures_dir:
        figures_dir.mkdir(parents=True, exist_ok=True)
        for name, png in figs.items():
            (figures_dir / f"{name}.png").write_bytes(png)
    if fmt == "md":
        if figures_dir:
            links = {k: str(figures_dir / f"{k}.png") for k in figs}
        elif len(run_dirs) == 1:  # link the run's own figures
            links = {p.stem: str(p) for p in sorted((Path(run_dirs[0]) / "figures").glob("*.png"))}
        else:
            links = None
        return markdown(summaries, links)
    return html_page(summaries, figs)


def write_junit(path: Path, summary: dict) -> None:
    """One test case per spec (the figures in the message); an aborted run adds a failing case."""
    cases = []
    failures = skipped = 0
    for s in summary["specs"]:
        msg = f"{s['signal']} = {s['value']} (limit {s['limit']}"
        msg += f", worst at t = {s['at_t']} s)" if s.get("at_t") is not None else ")"
        if s["skipped"]:
            skipped += 1
            inner = f"<skipped message={quoteattr('window outside the recorded run')}/>"
        elif not s["passed"]:
            failures += 1
            inner = f"<failure message={quoteattr(msg)}/>"
        else:
            inner = f"<system-out>{html.escape(msg)}</system-out>"
        cases.append(
            f"  <testcase classname={quoteattr(summary['name'])} name={quoteattr(s['name'])}>{inner}</testcase>"
        )
    errors = 0
    if summary["status"] != "completed":
        errors = 1
        cases.append(
            f'  <testcase classname={quoteattr(summary["name"])} name="run">'
            f"<error message={quoteattr(summary['error'] or 'aborted')}/></testcase>"
        )
    xml = (
        f'<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name={quoteattr(summary["name"])} '
        f'tests="{len(cases)}" failures="{failures}" errors="{errors}" skipped="{skipped}" '
        f'time="{summary["timing"]["wall_s"]:.3f}">\n' + "\n".join(cases) + "\n</testsuite>\n"
    )
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(xml)
