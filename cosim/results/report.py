"""Reports of one run or a comparison of several: Markdown, self-contained HTML, JUnit.

A report says what was run (controller, estimator, encoders, payload, sharing, the FMU, the
overrides, the versions) before it says what happened (the specs, the metrics, the figures of
:mod:`cosim.results.figures`). Every text that came from a file is escaped; the HTML page holds
its figures inline and loads nothing from outside.
"""

from __future__ import annotations

import base64
import dataclasses
import html
from pathlib import Path
from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

from . import figures as figs_mod
from .atomic import write_bytes, write_text
from .reading import read_columns, read_json, run_folder, upgrade

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "write_report",
    "write_junit",
    "markdown",
    "html_page",
    "figures",
    "compare_runs",
    "markdown_to_html",
    "write_figures",
]

UM = 1e6
MM = 1e3


def figures(runs, parallel: bool = True) -> dict[str, bytes]:
    """PNG figures (name -> bytes) overlaying one or more runs (see :mod:`cosim.results.figures`)."""
    return figs_mod.render(runs, parallel=parallel)


def _amplifier_rows(a: dict | None) -> list[str]:
    """One row per amplifier: its switch rate and its output's peak and RMS (summaries written before lack it)."""
    if not a:
        return []
    rows = []
    for i, (rate, peak, rms) in enumerate(zip(a["switch_rate_hz"], a["u_peak_v"], a["u_rms_v"], strict=True)):
        hz = "-" if rate is None else f"{rate:.0f}/s"
        rows.append(f"| amplifier {i + 1}: switches, peak / RMS output | {hz}, {_fmt(peak, 1.0, ' V')} / "
                    f"{_fmt(rms, 1.0, ' V')} |")  # fmt: skip
    return rows


def _fmt(v, scale=1.0, unit=""):
    return "-" if v is None else f"{v * scale:.4g}{unit}"


def _verdict(s: dict) -> str:
    return "skipped" if s["skipped"] else ("PASS" if s["passed"] else "FAIL")


def _spec_value(s: dict) -> str:
    if s.get("unit", "m") != "m":
        scale, unit = 1.0, " " + s["unit"]
    else:
        scale, unit = (UM, " um") if s["limit"] < 1e-4 else (MM, " mm")
    return f"{_fmt(s['value'], scale, unit)} / {_fmt(s['limit'], scale, unit)}"


def _esc(text) -> str:
    """Text from a file, safe in Markdown and HTML: no markup, no table breaks."""
    return html.escape(str(text), quote=False).replace("|", "\\|").replace("\n", " ")


def _wiring(w: dict) -> str:
    """The wiring in words: ``[[1, 2]]`` is one amplifier shared by motors 1 and 2 (older summaries: ``sharing``)."""
    amps = w.get("amplifiers")
    if amps is None:
        amps = [[1, 2]] if w.get("sharing") else [[1], [2]]
    if all(len(a) == 1 for a in amps):
        return f"one per motor {amps}"
    parts = [f"motors {', '.join(map(str, a))} share one" if len(a) > 1 else f"motor {a[0]} has its own" for a in amps]
    return f"{len(amps)} for {sum(map(len, amps))} motors {amps}: " + "; ".join(parts)


def _what_rows(s: dict) -> list[str]:
    w = s.get("run") or {}
    if not w:
        return []
    rows = []
    if w.get("description"):
        rows.append(("description", w["description"]))
    ctrl = w["controller"]
    if ctrl == "mpc":
        m = w.get("mpc") or {}
        text = f"MPC, N = {m.get('N')}, Ns = {m.get('Ns')}, {m.get('form')} form, backend {m.get('backend')}"
        if any(m.get("Q_arm") or []):
            text += f", Q_arm {m.get('Q_arm')}"
        rows.append(("controller", text))
        e = w.get("estimator") or {}
        if e.get("kind") == "ukf":
            extra = [
                k.replace("estimate_", "estimates ") for k in ("estimate_friction", "estimate_payload") if e.get(k)
            ]
            text = (
                f"UKF ({e.get('impl')}), {e.get('friction')} friction, updates at the {e.get('update_rate')} rate, "
                f"{e.get('measurement')} measurement"
            )
            rows.append(("estimator", text + "".join(f", {x}" for x in extra)))
        else:
            rows.append(("estimator", "full state (the plant's true state)"))
    elif ctrl == "fmu":
        c = w.get("controller_fmu") or {}
        rows.append(("controller", f"controller FMU {c.get('path')}, GUID {c.get('guid')}"))
    elif ctrl == "open_loop":
        o = w.get("open_loop") or {}
        what = ", ".join(o.get("inputs") or []) or "none"
        text = f"open loop (scripted voltages, no feedback): {what}"
        text += f", table {o['table']}" if o.get("table") else ""
        rows.append(("controller", text))
    else:
        lti = w.get("lti") or {}
        rows.append(("controller", f"switched LTI baseline, kp {lti.get('kp')}, gain scale {lti.get('gain_scale')}"))
    delay = w.get("command_delay")
    late = {True: ", each command one sample late", "sample": ", each command one sample late",
            "step": ", each command one plant step late"}.get(delay, "")  # fmt: skip
    if w.get("plant_model", "scara") != "scara":
        rows.append(("plant model", w["plant_model"]))
    rows.append(("rate", f"{w['rate_hz']:g} Hz" + late))
    rows.append(("amplifiers", _wiring(w)))
    bits, res, zero = w.get("encoder_bits"), w.get("encoder_resolution_rad"), w.get("encoder_zero_offset_rad")

    def each(v, fmt):
        return " / ".join(format(x, fmt) for x in v) if isinstance(v, list) else format(v, fmt)

    enc = f"{each(bits, 'd')} bit" if bits else f"{each(res, '.4g')} rad resolution"
    rows.append(("encoders", f"{enc}, zero offset {each(zero, '.4g')} rad"))
    if w.get("payload_kg") is not None:
        rows.append(("payload", f"{w['payload_kg']:g} kg"))
    if w.get("plant_parameters_changed"):
        changed = w["plant_parameters_changed"].items()
        rows.append(
            (
                "plant parameters",
                ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in changed),
            )
        )
    if w.get("model_parameters"):
        rows.append(("controller's model", ", ".join(f"{k} = {v:g}" for k, v in w["model_parameters"].items())))
    overrides = (s.get("source") or {}).get("overrides") or {}
    rows.append(("overrides", ", ".join(f"{k} = {v}" for k, v in overrides.items()) or "none (the file as it is)"))
    f = w.get("fmu") or {}
    fmu = f"{f.get('kind')} ({f.get('name')}), {f.get('model')}, FMI {f.get('fmi_version')}, GUID {f.get('guid')}"
    rows.append(("plant FMU", fmu))
    versions = (s.get("provenance") or {}).get("versions") or {}
    rows.append(("versions", ", ".join(f"{k} {v}" for k, v in versions.items())))
    return ["| what was run | |", "|---|---|", *[f"| {k} | {_esc(v)} |" for k, v in rows], ""]


def markdown(summaries: list[dict], figure_links: dict[str, str] | None = None, labels: list[str] | None = None) -> str:
    """A compact Markdown report: what was run, the specs and metrics (fits a CI job summary)."""
    lines = []
    if len(summaries) == 1:
        s = summaries[0]
        verdict = "PASSED" if s["passed"] else (s["status"].upper() if s["status"] != "completed" else "FAILED")
        lines += [f"## {_esc(labels[0] if labels else s['name'])}: {verdict}", ""]
        if s["error"]:
            lines += [f"**Run aborted:** {_esc(s['error'])}", ""]
        lines += _what_rows(s)
        lines += ["| spec | value / limit | verdict |", "|---|---|---|"]
        lines += [f"| {_esc(x['name'])} | {_spec_value(x)} | {_verdict(x)} |" for x in s["specs"]]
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
                f"| motors moving in {_esc(name)} (motor {' / '.join(str(i + 1) for i in range(len(f)))}) | "
                + " / ".join(f"{100 * x:.0f} %" for x in f) + " |"
                for name, f in (m.get("motor_moving_fraction") or {}).items()
            ],
            *_amplifier_rows(m.get("amplifiers")),
            f"| controller step p50 / p99 / max | {tm['controller_step']['p50_us']:.0f} / "
            f"{tm['controller_step']['p99_us']:.0f} / {tm['controller_step']['max_us']:.0f} us |",
            f"| deadline misses | {tm['deadline_misses']} of {tm.get('controller_steps', '?')} steps |",
            f"| wall / simulated time | {tm['wall_s']:.2f} s / {tm['sim_s']:.2f} s |",
            "",
            "The same scenario repeats these figures exactly on this platform; on another machine their last "
            "digits can differ (its linear-algebra kernels round differently), the verdicts seldom.",
        ]
    else:
        labels = labels or [s["name"] for s in summaries]
        names = list(dict.fromkeys(x["name"] for s in summaries for x in s["specs"]))
        lines += [
            "## Comparison",
            "",
            "| run | status | " + " | ".join(_esc(n) for n in names) + " | mean abs error |",
            "|---|---|" + "---|" * len(names) + "---|",
        ]
        for label, s in zip(labels, summaries, strict=True):
            by = {x["name"]: x for x in s["specs"]}
            cells = [f"{_spec_value(by[n])} {_verdict(by[n])}" if n in by else "-" for n in names]
            status = "PASS" if s["passed"] else (s["status"].upper() if s["error"] else "FAIL")
            mean = _fmt(s["metrics"]["abs_error_mean_m"], UM, " um")
            lines.append(f"| {_esc(label)} | {status} | " + " | ".join(cells) + f" | {mean} |")
        lines.append("")
        for label, s in zip(labels, summaries, strict=True):
            lines += [f"### {_esc(label)}", "", *_what_rows(s)]
    if figure_links:
        lines += [""] + [f"![{figs_mod.ALT.get(k, k)}]({v})" for k, v in figure_links.items()]
    return "\n".join(lines) + "\n"


def html_page(summaries: list[dict], figs: dict[str, bytes], labels: list[str] | None = None) -> str:
    """A self-contained HTML page (figures embedded)."""
    title = (labels[0] if labels else summaries[0]["name"]) if len(summaries) == 1 else "comparison"
    return markdown_to_html(markdown(summaries, labels=labels), figs, title)


def markdown_to_html(md: str, figs: dict[str, bytes], title: str) -> str:
    """The project's Markdown reports (headings, paragraphs, tables) as one self-contained page.

    The Markdown's text is already escaped (:func:`_esc`); it is kept as such, not escaped twice.
    """
    import re

    body = []
    in_table = False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])]
            if set("".join(cells)) <= set("-"):
                continue
            if not in_table:
                body.append("<table>")
                in_table = True
                tag = "th"
            else:
                tag = "td"
            row = "".join(f"<{tag} class='{_cls(c)}'>{_inline(c)}</{tag}>" for c in cells)
            body.append(f"<tr>{row}</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        heading = re.match(r"^(#{1,3}) (.*)", line)
        if heading:
            level = len(heading.group(1))
            body.append(f"<h{level}>{_inline(heading.group(2))}</h{level}>")
        elif line.startswith("!["):
            continue  # figure links: the figures are embedded below
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if in_table:
        body.append("</table>")
    for name, png in figs.items():
        data = base64.b64encode(png).decode()
        alt = quoteattr(figs_mod.ALT.get(name, name))
        body.append(f"<h3>{html.escape(name)}</h3><img alt={alt} src='data:image/png;base64,{data}'/>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse;"
        "margin:1em 0}td,th{border:1px solid #ccc;padding:4px 8px}.PASS{background:#dfd}.FAIL{background:#fdd}"
        "img{max-width:100%}"
    )
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><link rel='icon' href='data:,'>"
        f"<title>{html.escape(title)}</title>"
        f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n"
    )


def _inline(text: str) -> str:
    """Markdown inline text (already escaped) to HTML: bold and code spans; anything else stays text."""
    import re

    text = text.replace("<", "&lt;").replace(">", "&gt;")  # an unescaped angle bracket never becomes markup
    text = re.sub(r"&amp;(lt|gt|amp);", r"&\1;", text)
    text = re.sub(r"[*][*](.*?)[*][*]", r"<b>\1</b>", text)
    return re.sub(r"`([^`]*)`", r"<code>\1</code>", text)


def _cls(cell: str) -> str:
    return "PASS" if cell.endswith("PASS") else ("FAIL" if cell.endswith("FAIL") else "")


def _run_data(run_dir: Path, label: str | None = None) -> figs_mod.RunData:
    # columns, not DataFrames: pandas' import was a third of a report's time, and the figures need none of it
    run_dir = run_folder(run_dir)
    summary, ts = upgrade(read_json(run_dir / "summary.json"), read_columns(run_dir / "timeseries.parquet"))
    f = run_dir / "controller.parquet"
    ctrl = read_columns(f) if f.is_file() else None
    return figs_mod.RunData(label or summary["name"], summary, ts, ctrl)


def write_figures(out_dir: Path, summary: dict, ts: pd.DataFrame, ctrl: pd.DataFrame | None = None) -> dict[str, bytes]:
    """Render and write ``figures/*.png`` of one run; returns them for the HTML report."""
    figs = figures([figs_mod.RunData(summary["name"], summary, ts, ctrl)]) if figs_mod.n_rows(ts) else {}
    (out_dir / "figures").mkdir(exist_ok=True)
    for name, png in figs.items():
        write_bytes(out_dir / "figures" / f"{name}.png", png)
    return figs


def _figures_on_disk(run_dir: Path, runs) -> dict[str, bytes] | None:
    """One run's figures as its folder holds them (drawn by the run or an earlier report), if all are there."""
    names = figs_mod.names_for(runs)
    files = [Path(run_dir) / "figures" / f"{n}.png" for n in names]
    if not names or not all(f.is_file() for f in files):
        return None
    return {n: f.read_bytes() for n, f in zip(names, files, strict=True)}


def write_report(out_dir: Path, summary: dict, ts: pd.DataFrame, figs: dict[str, bytes] | None = None) -> None:
    """``figures/*.png`` (unless given, already written), ``report.md`` and ``report.html`` of one run."""
    if figs is None:
        figs = write_figures(out_dir, summary, ts)
    links = {k: f"figures/{k}.png" for k in figs}
    md = markdown([summary], links)
    if not figs and figs_mod.n_rows(ts):
        md += f"\nThe figures are not drawn yet: `cosim report {out_dir}` draws them.\n"
    write_text(out_dir / "report.md", md)
    write_text(out_dir / "report.html", html_page([summary], figs))


def comparison_labels(run_dirs: list[Path], summaries: list[dict]) -> list[str]:
    """Each run by its directory, and the scenario keys in which it differs from the first run."""
    from .compare import flat_keys
    from .reading import read_resolved

    flat = [flat_keys(read_resolved(d), values=True) for d in run_dirs]
    labels = []
    for i, d in enumerate(run_dirs):
        a, b = flat[0], flat[i]
        both = sorted(
            (k for k in set(a) & set(b) if a[k] != b[k] and k not in ("name", "description")),
            key=lambda k: (k.count("."), k),
        )
        diff = [f"{k} {a[k]} → {b[k]}" for k in both]  # what the first run had, and this one
        # keys of a block only one run has (an estimator under kind: mpc): named once, by the block
        blocks = sorted({k.rsplit(".", 1)[0] for k in set(a) ^ set(b) if "." in k}, key=len)
        for blk in blocks:
            if not any(blk.startswith(o + ".") for o in blocks if o != blk):
                diff.append(f"{'with' if any(k.startswith(blk + '.') for k in b) else 'without'} {blk}")
        shown = ", ".join(diff[:3]) + (", ..." if len(diff) > 3 else "")
        labels.append(f"{Path(d).name}" + (f" ({shown})" if shown and i else ""))
    return labels


def compare_runs(run_dirs: list[Path], fmt: str = "md", figures_dir: Path | None = None, draw_missing: bool = False
                 ) -> str:  # fmt: skip
    """The report of one run, or the comparison of several, as Markdown or HTML text.

    Runs are labelled by their directory and the keys in which they differ from the first; every
    figure overlays every run. With ``figures_dir`` the figures are also written there as PNG files.
    ``draw_missing``: one run whose figures were not drawn yet gets them (and its reports with them).
    """
    runs = [_run_data(d) for d in run_dirs]  # each folder read once
    if draw_missing and len(runs) == 1 and figs_mod.n_rows(runs[0].ts) and _figures_on_disk(run_dirs[0], runs) is None:
        r = runs[0]
        write_report(Path(run_dirs[0]), r.summary, r.ts, write_figures(Path(run_dirs[0]), r.summary, r.ts, r.ctrl))
    summaries = [r.summary for r in runs]
    labels = comparison_labels(run_dirs, summaries) if len(run_dirs) > 1 else None
    if labels:
        runs = [dataclasses.replace(r, label=lab) for r, lab in zip(runs, labels, strict=True)]
    figs = {}
    if fmt == "html" or figures_dir:
        figs = (_figures_on_disk(run_dirs[0], runs) if len(run_dirs) == 1 else None) or figures(runs)
    if figures_dir:
        figures_dir.mkdir(parents=True, exist_ok=True)
        for name, png in figs.items():
            write_bytes(figures_dir / f"{name}.png", png)
    if fmt == "md":
        if figures_dir:
            links = {k: str(figures_dir / f"{k}.png") for k in figs}
        elif len(run_dirs) == 1:  # link the run's own figures
            order = figs_mod.names_for(runs)
            present = {p.stem: str(p) for p in (Path(run_dirs[0]) / "figures").glob("*.png")}
            links = {k: present[k] for k in order if k in present}
        else:
            links = None
        return markdown(summaries, links, labels)
    return html_page(summaries, figs, labels)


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
    write_text(path, xml)
