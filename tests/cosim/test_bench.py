import json

from cosim.cli import main


def test_bench_json_has_every_key_and_the_reference_agrees(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--json", str(out), "--repeat", "1", "--miqp-instances", "3", "--quiet"]) == 0
    b = json.loads(out.read_text())
    for key in ("mpc_ns3", "mpc_full", "mpc_full_tight", "cvxpy_reference", "ukf", "estimator", "estimator_imm",
                "plant_step", "mpc4", "ukf4"):
        assert set(b[key]) >= {"p50_us", "p99_us", "max_us", "n"} and b[key]["n"] > 0
        assert 0 < b[key]["p50_us"] <= b[key]["p99_us"] <= b[key]["max_us"]
    assert {"scenario", "wall_s", "sim_s"} <= set(b["closed_loop"])
    four = b["closed_loop4"]  # the four-axis machine's whole sample: estimator, assembly and MPC
    assert four["scenario"] == "scara4_pick_place" and 0 < four["controller_step"]["p50_us"] <= four[
        "controller_step"]["p99_us"]  # fmt: skip
    assert b["cvxpy_reference"]["agrees_with_fast"] is True
    iso = b["isolation"]  # the isolated and the in-process path, measured in the same run
    assert iso["per_step"]["in_process_us"] > 0 and iso["per_step"]["isolated_us"] > 0
    assert iso["per_run"]["in_process_s"] > 0 and iso["per_run"]["ratio"] > 0
    assert b["miqp"]["SCIP"]["installed"] and b["miqp"]["SCIP"]["agrees_with_fast"] is True
    assert b["miqp"]["SCIP"]["n"] == 3
    assert b["tails"]["mpc_full_tight"]["slowest_1pct_n"] >= 1
    w, wf = b["whole_run"], b["whole_run_figures"]  # the whole process of the main job, and its parts
    assert b["whole_run_s"] == w["process_s"] and w["repeat"] == 3 and wf["repeat"] == 1
    for x in (w, wf):
        parts = ("startup_imports_s", "precompute_s", "loop_s", "metrics_s", "files_s", "figures_s", "other_s")
        assert all(x[k] >= 0 for k in parts) and x["loop_s"] > 0
        assert sum(x[k] for k in parts) <= x["process_s"] * 1.25  # the parts lie inside the whole (medians of each)
    assert w["figures_s"] == 0 and wf["figures_s"] > 0  # drawn only when asked
    assert w["first_report_html_s"] > 0 and w["first_report_md_s"] > 0 and "first_report_md_s" not in wf
    if b["daqp_ns3"].get("installed", True):  # the DAQP peer, where daqp is installed
        assert b["daqp_ns3_agrees"] > 0.95 and b["daqp_ns3"]["n"] == b["mpc_ns3"]["n"]
    assert "fast / CVXPY reference" in capsys.readouterr().out
