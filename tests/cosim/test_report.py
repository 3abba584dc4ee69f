"""Reports that describe themselves: what was run, every figure readable (no clipped text), escaped input."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.cli import main
from cosim.results import figures
from cosim.results.report import _run_data

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    a, b = tmp / "mpc_ukf", tmp / "lti_longer_directory_name"
    assert main(["run", str(SCENARIOS / "mpc_ukf_switched_12bit.yaml"), "--quiet", "--out", str(a), "--figures",
                 "--set", "duration=1.5", "--set", "plant.parameters.M_L=0.25"]) in (0, 1)  # fmt: skip
    assert main(["run", str(SCENARIOS / "lti_switched_12bit.yaml"), "--quiet", "--out", str(b),
                 "--set", "duration=1.5"]) in (0, 1)  # fmt: skip
    return a, b


def _outside(fig) -> list[str]:
    import matplotlib.text

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    bad = []
    # tick labels of locations outside an axis' view are kept but not drawn: leave them out
    hidden = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo - 1e-9 * abs(hi - lo) <= tick.get_loc() <= hi + 1e-9 * abs(hi - lo):
                    hidden.update({id(tick.label1), id(tick.label2)})
    for t in fig.findobj(matplotlib.text.Text):
        if not t.get_visible() or not t.get_text().strip() or id(t) in hidden:
            continue
        e = t.get_window_extent(renderer)
        if e.x0 < box.x0 - 1 or e.y0 < box.y0 - 1 or e.x1 > box.x1 + 1 or e.y1 > box.y1 + 1:
            bad.append(f"{t.get_text()!r} at {e.bounds}")
    return bad


def _every_figure(two_runs):
    """``(name, fig)`` of every figure of the first run alone and of the two overlaid (each closed after use)."""
    a, b = two_runs
    one = [_run_data(a)]
    both = [_run_data(a, "mpc_ukf (plant.parameters.M_L=0.25, ...)"), _run_data(b, "lti_longer_directory_name")]
    for runs in (one, both):
        for name in figures.names_for(runs):
            fig = figures.draw(name, runs)
            try:
                yield name, fig
            finally:
                figures.plt_module().close(fig)


def test_every_text_of_every_figure_lies_inside_the_figure(two_runs):
    for name, fig in _every_figure(two_runs):
        assert _outside(fig) == [], name


def _covered(fig) -> list[str]:
    """Each legend that covers more than 1 % of its axes' visible curve points (display coordinates)."""
    import numpy as np

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    bad = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None:
            continue
        lb, ab = leg.get_window_extent(renderer), ax.get_window_extent(renderer)
        total = inside = 0
        for line in ax.get_lines():
            d = ax.transData.transform(np.asarray(line.get_xydata(), float).reshape(-1, 2))
            d = d[np.isfinite(d).all(axis=1)]
            d = d[(d[:, 0] >= ab.x0) & (d[:, 0] <= ab.x1) & (d[:, 1] >= ab.y0) & (d[:, 1] <= ab.y1)]
            total += len(d)
            inside += int(((d[:, 0] >= lb.x0) & (d[:, 0] <= lb.x1) & (d[:, 1] >= lb.y0) & (d[:, 1] <= lb.y1)).sum())
        if total and inside > 0.01 * total:
            bad.append(f"{ax.get_title()!r}: {inside} of {total} points under the legend")
    return bad


def test_no_legend_covers_the_curves(two_runs):
    for name, fig in _every_figure(two_runs):
        assert _covered(fig) == [], name


def test_the_legend_check_sees_a_covered_curve():
    plt = figures.plt_module()
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1], [1, 1], marker=".", markevery=1, label="a curve along the top")
    ax.plot(np.linspace(0, 1, 200), np.ones(200), label="the same, finely sampled")
    ax.set_ylim(0, 1.05)
    ax.legend(loc="upper right")
    try:
        assert _covered(fig)
    finally:
        plt.close(fig)


def test_the_clipping_check_sees_a_clipped_label():
    plt = figures.plt_module()
    fig, ax = plt.subplots(figsize=(3, 2))
    fig.subplots_adjust(left=0.0)  # no room for the y label
    ax.set_ylabel("a long y label that cannot fit")
    try:
        assert _outside(fig)
    finally:
        plt.close(fig)


def test_a_run_report_says_what_was_run_and_has_every_figure(two_runs):
    a, _ = two_runs
    md = (a / "report.md").read_text()
    for text in ("| what was run | |", "MPC, N = 10, Ns = 3", "UKF (compiled), karnopp friction", "12 bit",
                 "payload | 0.25 kg", "plant.parameters.M_L = 0.25", "motors 1, 2 share one", "GUID",
                 "numpy"):  # fmt: skip
        assert text in md, text
    names = {p.stem for p in (a / "figures").glob("*.png")}
    assert names == {"path", "joints", "abs_error", "line_error", "commands", "estimation", "step_times"}
    page = (a / "report.html").read_text()
    imgs = re.findall(r"<img alt=\"([^\"]+)\" src='data:image/png;base64,", page)
    assert len(imgs) == 7 and all(len(x) > 20 for x in imgs)  # alt text on every figure, all inline
    assert "http://" not in page and "https://" not in page  # nothing loaded from outside


def test_a_comparison_labels_runs_by_directory_and_differences(two_runs, capsys):
    a, b = two_runs
    capsys.readouterr()
    assert main(["report", str(a), str(b)]) == 0
    md = capsys.readouterr().out
    assert "| mpc_ukf |" in md and "lti_longer_directory_name (controller.kind mpc → lti" in md
    assert md.count("| what was run | |") == 2


def test_a_comparison_names_a_changed_wiring_as_one_value(tmp_path):
    """A list without mappings (a wiring, an offset per encoder) is one value in a label, as a person reads it:
    not its items as keys (`controller.amplifiers.0.2 3 -> 4, with controller.amplifiers.1`)."""
    from cosim.results.report import comparison_labels

    base = {"name": "x", "controller": {"amplifiers": [[1, 2, 3, 4]]}, "sensors": {"encoder_bits": [12, 12]},
            "specs": [{"name": "a", "max": 1.0e-5}]}  # fmt: skip
    other = {"name": "x", "controller": {"amplifiers": [[1, 2, 4], [3]]}, "sensors": {"encoder_bits": [12, 12]},
             "specs": [{"name": "a", "max": 2.0e-5}]}  # fmt: skip
    dirs = []
    for name, data in (("one", base), ("two", other)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "scenario.resolved.yaml").write_text(yaml.safe_dump(data))
        dirs.append(tmp_path / name)
    labels = comparison_labels(dirs, [{}, {}])
    assert labels == ["one", "two (controller.amplifiers [[1, 2, 3, 4]] → [[1, 2, 4], [3]], specs.0.max 1e-05 → 2e-05)"]


def test_markup_in_a_description_is_shown_as_text(tmp_path):
    data = yaml.safe_load((SCENARIOS / "lti_switched_12bit.yaml").read_text())
    data["duration"] = 0.2
    data["description"] = "<script>alert(1)</script> <img src=x onerror=alert(2)> | a & b"
    f = tmp_path / "markup.yaml"
    f.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["run", str(f), "--quiet", "--out", str(out)]) == 0
    page = (out / "report.html").read_text()
    assert "<script" not in page and "<img src=x" not in page and "onerror=alert(2)>" not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page and "a &amp; b" in page
    md = (out / "report.md").read_text()
    assert "<script>" not in md and "&lt;script&gt;" in md
    assert json.loads((out / "summary.json").read_text())["run"]["description"] == data["description"]


def test_the_estimation_figure_of_the_four_axis_machine_compares_like_with_like(tmp_path):
    """Each of the 16 estimated states against its own true state: a mapping by the two-axis layout would plot
    the lift's height against motor 1's angle (errors of hundreds of radians)."""
    out = tmp_path / "four"
    assert main(["run", str(SCENARIOS / "scara4_pick_place.yaml"), "--quiet", "--out", str(out),
                 "--set", "duration=0.4"]) in (0, 1)  # fmt: skip
    fig = figures.draw("estimation", [_run_data(out)])
    try:
        labels = {line.get_label().split(" ")[0]: line for ax in fig.axes[:4] for line in ax.get_lines()}
        assert {"theta1", "z", "psi", "theta_m3", "theta_m4", "dz", "dtheta_m4"} <= set(labels)
        assert np.nanmax(np.abs(labels["theta_m1"].get_ydata())) < 5.0  # mrad: within a few 12-bit codes
        assert np.nanmax(np.abs(labels["z"].get_ydata())) < 100.0  # um
    finally:
        figures.plt_module().close(fig)


def test_a_runs_report_loads_neither_pandas_nor_the_scenario_model(two_runs, tmp_path):
    """The first report of a run draws its figures from columns read with pyarrow alone: pandas and the
    scenario model (pydantic) were half of that command's time before its figures."""
    import shutil
    import subprocess
    import sys

    a = tmp_path / "run"
    shutil.copytree(two_runs[0], a)
    shutil.rmtree(a / "figures")  # drawn by this report
    code = (
        "import sys; from cosim.cli import main; "
        f"rc = main(['report', {str(a)!r}, '--out', {str(tmp_path / 'r.html')!r}]); "
        "print(rc, 'pandas' in sys.modules, 'pydantic' in sys.modules, 'cosim.scenario' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out[-4:] == ["0", "False", "False", "False"]
    assert (tmp_path / "r.html").stat().st_size > 100_000  # the figures are in it
    assert len(list((a / "figures").glob("*.png"))) == 7
