"""The report a user gets after ``proxops sweep STUDY`` (QA round 2).

Campaign folders are written by hand here (study summary, campaign records, a figure) so that
each check compares the report against values typed into the test, not against the code that
builds it. The CLI wiring is checked with the sweep functions replaced by a stub that writes
such a folder: what is tested is that every sweep command writes a report naming itself.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from proxops.report.figures import figure_context
from proxops.report.html import set_invocation
from proxops.report.study import build_study_report, case_rows, split_statistics


@pytest.fixture(autouse=True)
def _no_recorded_command():
    set_invocation(None)
    yield
    set_invocation(None)


def _cells(text: str, first: str) -> list[str]:
    """The cells of the table row whose first cell is ``first``."""
    for row in re.findall(r"<tr[^>]*>(.*?)</tr>", text, flags=re.S):
        cells = [html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row, flags=re.S)]
        if cells and cells[0] == first:
            return cells
    raise AssertionError(f"no row {first!r}")


def _campaign(folder: Path, summary: dict[str, Any], records: list[dict[str, Any]]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "study_summary.json").write_text(json.dumps(summary))
    (folder / "campaign.json").write_text(json.dumps({"records": records}))
    with figure_context(folder / "figures" / "mc_dv.png") as (_, ax):
        ax.plot([0, 1], [1, 2])
        ax.set(xlabel="run", ylabel="dV [m/s]")
    return folder


_RDV_SUMMARY = {
    "scenario": "lightweight",
    "measured": {"runs": 2, "dv_mpc_m_s": {"mean": 3.15, "std": 0.03, "min": 3.1, "max": 3.2},
                 "terminal_position_error_m": {"mean": 0.5, "std": 0.2, "min": 0.3, "max": 0.7},
                 "nlp_solve_s": 60.0},
    "thesis": {"dv_mpc_m_s": {"mean": 3.1481, "std": 0.0266}, "nlp_solve_s": 68.93,
               "only_in_thesis_m": 1.0},
}
_RECORDS = [
    {"case_index": 0, "params": {"seed": 7, "vehicle": "lightweight"}, "error": None,
     "wall_s": 1.5, "result": {"dv_mpc_m_s": 3.1, "los": {"violations": 0}}},
    {"case_index": 1, "params": {"seed": 8, "vehicle": "lightweight"},
     "error": "RuntimeError: QP failed", "wall_s": 2.5, "result": {}},
]


def test_study_report_puts_the_seed_table_first_and_pivots_statistics(tmp_path: Path) -> None:
    folder = _campaign(tmp_path / "mc", _RDV_SUMMARY, _RECORDS)
    text = build_study_report(folder, "Rendezvous MC").read_text()
    # the run-vs-seed table comes before the summary, with the run's and the thesis's values
    assert text.index("This run beside the seed") < text.index("<h2>Summary</h2>")
    assert _cells(text, "dv_mpc_m_s.mean")[1:4] == ["3.15", "3.1481", "m/s"]
    assert _cells(text, "dv_mpc_m_s.std")[1:4] == ["0.03", "0.0266", "m/s"]
    assert _cells(text, "nlp_solve_s")[1:4] == ["60", "68.93", "s"]
    assert "only_in_thesis_m" not in text.split("<h2>Summary</h2>")[0]  # no run value: no row
    # a {mean, std, min, max} block is one row of the statistics table, not four lines
    assert _cells(text, "measured.terminal_position_error_m") == [
        "measured.terminal_position_error_m", "0.5", "0.2", "0.3", "0.7", "m"]
    assert "measured.terminal_position_error_m.mean" not in text
    # the case table: the varying parameter (seed), not the constant one (vehicle)
    assert _cells(text, "0")[:4] == ["0", "7", "", "1.5"]
    assert _cells(text, "1")[:4] == ["1", "8", "RuntimeError: QP failed", "2.5"]
    assert "<th>vehicle</th>" not in text
    assert 'class="error"' in text  # the failed case is marked
    assert "figures/mc_dv.png" in text


def test_study_report_names_the_command_and_embeds_its_config_file(tmp_path: Path) -> None:
    folder = _campaign(tmp_path / "mc", _RDV_SUMMARY, _RECORDS)
    cfg = tmp_path / "my scenario.toml"
    cfg.write_text('[mpc]\nhorizon = 12  # <b>\n')
    set_invocation(["sweep", "rendezvous-mc", "--config", str(cfg), "--runs", "2"])
    text = build_study_report(folder, "t").read_text()
    prov = text.split("<h2>Provenance</h2>")[1]
    assert "proxops sweep rendezvous-mc --config" in prov
    assert html.escape('horizon = 12  # <b>') in prov  # verbatim and escaped
    assert "in this folder" not in prov  # the file is outside the campaign folder: its path
    assert str(cfg) in html.unescape(prov)


def test_study_report_without_a_summary_is_a_clear_error(tmp_path: Path) -> None:
    from proxops.validation import InputError

    with pytest.raises(InputError, match=r"study_summary\.json"):
        build_study_report(tmp_path, "t")


def test_case_rows_caps_the_columns_and_lists_what_it_left_out() -> None:
    recs = [{"case_index": i, "params": {"x": i}, "error": None, "wall_s": 1.0,
             "result": {f"r{j:02d}": j for j in range(20)}} for i in range(2)]
    rows, left = case_rows(recs)
    assert list(rows[0]) == ["case", "x", "error", "wall_s", *(f"r{j:02d}" for j in range(10))]
    assert left == [f"r{j:02d}" for j in range(10, 20)]


def test_split_statistics_keeps_the_rest_nested() -> None:
    rest, rows = split_statistics({"a": {"fuel_kg": {"mean": 1.0, "max": 2.0}, "n": 3},
                                   "b": 1, "c": {"mean": "x"}})
    assert rest == {"a": {"n": 3}, "b": 1, "c": {"mean": "x"}}  # a text "mean" is no statistic
    assert rows == [{"quantity": "a.fuel_kg", "mean": 1.0, "max": 2.0, "unit": "kg"}]


# ---------------------------------------------------------------------------------------------
# the study-specific seed tables (values typed from the thesis, seed 001)


def test_nrho_mc_report_compares_with_the_thesis_figures() -> None:
    from proxops.cli.study_reports import nrho_comparison

    s = {"runs": 4, "robust": {"los_satisfied_pct": 75.0, "los_satisfied_ci95_pct": [30, 95],
                               "dv_l1_mean_m_s": 0.50},
         "nominal": {"los_satisfied_pct": 25.0, "los_satisfied_ci95_pct": [5, 70],
                     "dv_l1_mean_m_s": 0.45},
         "dv_ratio_robust_over_nominal": 0.50 / 0.45}
    rows = {r["quantity"]: r for r in nrho_comparison(s, "impulsive")}
    # thesis Sec. 4.5.2: 100 % / 5 % LOS satisfied, 0.4745 / 0.4312 m/s
    assert (rows["robust: LOS satisfied"]["run"], rows["robust: LOS satisfied"]
            ["seed (thesis)"]) == (75.0, 100.0)
    assert rows["non-robust: LOS satisfied"]["seed (thesis)"] == 5.0
    assert rows["robust: mean sum of L1 impulses"]["seed (thesis)"] == 0.4745
    assert rows["non-robust: mean sum of L1 impulses"]["run"] == 0.45
    assert rows["dV ratio robust / non-robust"]["seed (thesis)"] == pytest.approx(1.1004, 1e-4)
    assert "95 % CI 30.0-95.0 %" in rows["robust: LOS satisfied"]["note"]
    c = {r["quantity"]: r for r in nrho_comparison(
        {"runs": 1, "robust": {"los_satisfied_pct": 100.0}, "nominal": {},
         "effort_ratio_robust_over_nominal": 3.8}, "continuous")}
    # Sec. 4.5.3: 80 % / 7 %, effort 0.0779 / 0.2421, so the ratio 0.32
    assert c["robust: LOS satisfied"]["seed (thesis)"] == 80.0
    assert c["non-robust: LOS satisfied"]["seed (thesis)"] == 7.0
    assert c["effort ratio robust / non-robust"]["seed (thesis)"] == pytest.approx(0.3218, 1e-3)
    assert c["effort ratio robust / non-robust"]["run"] == 3.8
    assert c["effort ratio robust / non-robust"]["note"] == ""  # no interval in the summary
    c = {r["quantity"]: r for r in nrho_comparison(
        {"runs": 100, "robust": {}, "nominal": {}, "effort_ratio_robust_over_nominal": 0.25,
         "effort_ratio_ci95_bootstrap": [0.181, 0.334]}, "continuous")}
    assert c["effort ratio robust / non-robust"]["note"] == ("paired bootstrap 95 % CI "
                                                              "0.181-0.334")


def test_hovering_report_compares_time_in_box_and_table_5_2() -> None:
    from proxops.cli.study_reports import hovering_comparison

    s = {"cases_ok": 2, "scenario": "quick", "controllers": {
        "event": {"time_in_box_pct": {"mean": 99.0}, "controller_cpu_s": {"mean": 2.0}},
        "global": {"time_in_box_pct": {"mean": 96.0}, "controller_cpu_s": {"mean": 3.0}}},
        "cpu_ratio_global_over_event": 1.5}
    rows = {r["quantity"]: r for r in hovering_comparison(s)}
    # thesis Sec. 5.6.2: 98.66 / 99.62 / 95.43 / 91.38 %; Table 5.2: 21.223 / 245.60 / 66.500 s
    assert rows["event: time in the box (mean over the cases)"]["run"] == 99.0
    assert rows["event: time in the box (mean over the cases)"]["seed (thesis)"] == 98.66
    assert rows["global-30: time in the box (mean over the cases)"]["seed (thesis)"] == 91.38
    assert rows["global-30: time in the box (mean over the cases)"]["run"] is None
    assert rows["event: time in the box (mean over the cases)"]["note"] == \
        "2 cases (scenario 'quick'); thesis: 50"
    assert rows["CPU ratio global / event (Table 5.2)"]["run"] == 1.5
    assert rows["CPU ratio global / event (Table 5.2)"]["seed (thesis)"] == pytest.approx(
        245.60 / 21.223)


def test_eros_report_puts_each_inclination_beside_its_thesis_column() -> None:
    from proxops.cli.study_reports import eros_comparison

    s = {"study": "eros-inclination", "days": 0.5,
         "measured": {"learning": {"per_inclination": {"90": {"fuel_kg": 0.01,
                                                               "dR_mean_m": 20.0,
                                                               "dR_max_m": 40.0,
                                                               "torque_mean_mNm": 0.07}},
                                   "average": {"fuel_kg": 0.01, "dR_mean_m": 20.0,
                                               "dR_max_m": 40.0}}}}
    rows = {r["quantity"]: r for r in eros_comparison(s)}
    # thesis Table 6.5 (learning) at i0 = 90 deg: 1.3926 kg, 298.72 m, 811.80 m; average 1.5225
    q = "learning, i0 = 90 deg: fuel_kg (table_6_5_learning)"
    assert (rows[q]["run"], rows[q]["seed (thesis)"], rows[q]["unit"]) == (0.01, 1.3926, "kg")
    assert rows["learning, i0 = 90 deg: dR_max_m (table_6_5_learning)"]["seed (thesis)"] == 811.80
    avg = rows["learning, average over the run's inclinations: fuel_kg (table_6_5_learning)"]
    assert avg["seed (thesis)"] == 1.5225 and "average over all five" in avg["note"]
    assert "0.5 days; thesis: 14 days" in rows[q]["note"]
    assert not any("i0 = 30 deg" in k for k in rows)  # not run: no row
    # Table 6.6 (learning): mean torque 0.5005 mN m at i0 = 90 deg
    t = rows["learning, i0 = 90 deg: torque_mean_mNm (table_6_6_learning_torque_mNm)"]
    assert (t["seed (thesis)"], t["unit"]) == (0.5005, "mN·m")
    ins = eros_comparison({**s, "study": "eros-insertion", "a0_km": [34.0]})
    ins = {r["quantity"]: r for r in ins}
    # Table 6.8 (learning) at i0 = 90 deg: 1.4034 kg, averaged over a0 = 33..35 km
    q = "learning, i0 = 90 deg: fuel_kg (table_6_8_learning)"
    assert ins[q]["seed (thesis)"] == 1.4034
    assert "run: mean over a0 = 34 km; thesis: over 33-35 km" in ins[q]["note"]
    g = eros_comparison({"study": "eros-constellation", "days": 1.0, "measured": {},
                         "gravity": {"3 sats": {
                             "measured": {"final_error_pct": {"C20": 1.0},
                                          "convergence_time_h": {"C20": None}},
                             "thesis": {"final_error_pct": {"C20": 0.3490},
                                        "convergence_time_h": {"C20": None}}}}})
    g = {r["quantity"]: r for r in g}
    assert not any(k.startswith("i0") for k in g)  # a constellation row is named "3 sats"
    assert g["3 sats: C20 final_error_pct"]["seed (thesis)"] == 0.3490
    assert g["3 sats: C20 convergence_time_h"]["run"] == "no convergence"
    assert g["3 sats: C20 convergence_time_h"]["seed (thesis)"] == "no convergence"


# ---------------------------------------------------------------------------------------------
# the CLI: every sweep command writes the report


def _fake_records() -> list[dict[str, Any]]:
    return [{"case_index": 0, "params": {"seed": 1}, "result": {"x_m": 1.0}, "error": None,
             "traceback": None, "wall_s": 0.1}]


_RDV_STUDY = {"measured": {"dv_mpc_m_s": {"mean": 3.1, "std": 0.1}}}
_ROA_RECORDS = [{"case_index": 0, "params": {"point": 0}, "error": None, "wall_s": 0.1,
                 "result": {"converged": True, "feasible_from_start": True}}]


@pytest.mark.parametrize("argv, target, summary, returned, heading", [
    (["sweep", "hovering-saturation", "--preset", "quick", "--cases", "2"],
     "proxops.scenarios.hovering.run_hovering_sweep",
     {"cases_ok": 1, "cases": 1, "controllers": {}}, None, "impulse saturation"),
    (["sweep", "hovering-eccentricity", "--preset", "quick", "--cases", "2"],
     "proxops.scenarios.hovering.run_hovering_sweep",
     {"cases_ok": 1, "cases": 1, "controllers": {}}, None, "Table 5.2"),
    (["sweep", "nrho-mc", "--runs", "1"], "proxops.scenarios.nrho.sweep.run_mc",
     {"runs": 1, "failed": 0, "robust": {"los_satisfied_pct": 100.0},
      "nominal": {"los_satisfied_pct": 0.0}}, None, "impulsive actuation"),
    (["sweep", "nrho-location", "--cases", "1"],
     "proxops.scenarios.nrho.sweep.run_location_study", {"solved": 1}, None,
     "dV along the orbit"),
    (["sweep", "rendezvous-mc", "--vehicle", "lightweight", "--runs", "1"],
     "proxops.scenarios.rendezvous.sweep.run_monte_carlo", _RDV_STUDY,
     (_fake_records(), _RDV_STUDY), "Tables 3.4-3.6"),
    (["sweep", "eros-inclination", "--days", "0.01", "--inclinations", "90"],
     "proxops.scenarios.eros.sweep.run_eros_sweep",
     {"study": "eros-inclination", "days": 0.01, "measured": {}}, None, "Tables 6.4-6.7"),
    (["sweep", "eros-constellation", "--days", "0.01", "--inclinations", "90",
      "--navigation", "ukf"], "proxops.scenarios.eros.sweep.run_eros_sweep",
     {"study": "eros-constellation", "days": 0.01, "measured": {}}, None, "Tables 6.14-6.16"),
    (["sweep", "ibs-roa", "--points", "1"], "proxops.scenarios.ibs_deorbit.sweep.run_roa_sweep",
     None, (_ROA_RECORDS, "fig16_roa.png"), "region of attraction"),
])
def test_every_sweep_command_writes_its_report(tmp_path: Path, monkeypatch, capsys, argv,
                                                target, summary, returned, heading) -> None:
    import importlib

    from proxops.cli import main

    out = tmp_path / "out"

    def fake(*args: Any, **kw: Any):
        out.mkdir(parents=True, exist_ok=True)
        if summary is not None:
            (out / "study_summary.json").write_text(json.dumps(summary))
        (out / "campaign.json").write_text(json.dumps({"records": _fake_records()}))
        return returned if returned is not None else (_fake_records(), summary)

    module, name = target.rsplit(".", 1)
    monkeypatch.setattr(importlib.import_module(module), name, fake)
    code = main([*argv, "--out", str(out), "--quiet", "--workers", "1"])
    stdout = capsys.readouterr().out
    assert code == 0
    report = out / "report.html"
    assert f"report:  {report}" in stdout
    text = report.read_text()
    assert heading in text
    assert html.escape(" ".join(["proxops", *argv])) in text  # the command, in the report


def test_a_sweep_without_a_summary_says_there_is_no_report(tmp_path: Path, capsys) -> None:
    from proxops.cli.study_reports import print_study_report

    assert print_study_report("nrho-mc", tmp_path) is None
    assert "report:  not written" in capsys.readouterr().out


# ---------------------------------------------------------------------------------------------
# figures


def test_hovering_fuel_figure_leaves_zero_fuel_off_its_log_axis(tmp_path: Path,
                                                                monkeypatch) -> None:
    from proxops.scenarios.hovering import figures as hf

    seen = {}
    real = hf.save_figure

    def keep(fig, path):
        seen[Path(path).name] = [(ln.get_label(), np.asarray(ln.get_ydata(), float))
                                 for ax in fig.axes for ln in ax.get_lines()], \
            [t.get_text() for ax in fig.axes for t in ax.texts]
        return real(fig, path)

    monkeypatch.setattr(hf, "save_figure", keep)
    recs = [{"params": {"e0": e0}, "result": {"controllers": {
        "event": {"fuel_m_s": f, "time_in_box_pct": 100.0},
        "global-30": {"fuel_m_s": g, "fuel_computed_m_s": 0.01}}}}
        for e0, f, g in ((0.0, 0.001, 0.0), (0.3, 0.002, 0.004))]
    hf.sweep_figures("hovering-eccentricity", recs, tmp_path)
    lines, texts = seen["fig5_17_fuel.png"]
    for label, y in lines:
        finite = y[np.isfinite(y)]
        assert np.all(finite > 0), label  # nothing at or below 0 on the log axis
    g30 = next(y for label, y in lines if label == "global stable, tau_I = 30 deg")
    assert np.isnan(g30[0]) and g30[1] == pytest.approx(0.4)  # 0.004 m/s = 0.4 cm/s
    assert any("1 point(s) of 0 cm/s" in t for t in texts)


def test_ibs_mc_distribution_table_gives_each_metric_its_unit() -> None:
    from proxops.scenarios.ibs_deorbit.montecarlo import distribution_table

    stats = {"min": 1.0, "median": 2.0, "mean": 2.0, "max": 3.0}
    rows = {r["metric"]: r for r in distribution_table(
        {"fuel_total_kg": stats, "deorbit_days": stats, "cold_gas_share_pct": stats,
         "max_target_rate_deg_s": stats, "w_margin_min": stats, "firings_radial": stats,
         "failed": 0})}
    units = {k: r["unit"] for k, r in rows.items()}
    assert units == {"fuel_total_kg": "kg", "deorbit_days": "days", "cold_gas_share_pct": "%",
                     "max_target_rate_deg_s": "deg/s", "w_margin_min": "",  # not minutes
                     "firings_radial": ""}
    assert rows["fuel_total_kg"]["max"] == 3.0


def test_a_report_without_config_toml_embeds_the_commands_config_file(tmp_path: Path) -> None:
    from proxops.report.html import build_report

    cfg = tmp_path / "mc.toml"
    cfg.write_text("[simulation]\nseed = 3\n")
    set_invocation(["sweep", "ibs-mc", "--config", str(cfg)])
    text = build_report(tmp_path / "campaign", "t", {"runs": 2}).read_text()
    assert "seed = 3" in text.split("<h2>Provenance</h2>")[1]


def test_a_long_study_note_is_shown_whole_not_cut(tmp_path: Path) -> None:
    note = "terminal_attitude_error_deg is the rotation angle " + "x" * 400 + " END"
    folder = _campaign(tmp_path / "mc", {**_RDV_SUMMARY, "notes": note}, _RECORDS)
    text = build_study_report(folder, "t").read_text()
    assert "x" * 400 + " END" in text


def test_rendezvous_mc_histograms_label_their_counts(tmp_path: Path, monkeypatch) -> None:
    from proxops.scenarios.rendezvous import sweep as rs

    seen = {}
    monkeypatch.setattr(rs, "save_figure", lambda fig, path: seen.update(
        y=[ax.get_ylabel() for ax in fig.axes], t=[[t.get_text() for t in ax.texts]
                                                   for ax in fig.axes]))
    res = {"dv_mpc_m_s": 3.1, "terminal_position_error_m": 0.5,
           "terminal_velocity_error_m_s": 0.01, "terminal_attitude_error_deg": 20.0}
    study = {"scenario": "lightweight", "thesis": {"dv_mpc_m_s": {"mean": 3.1481}}}
    rs._figures(study, [{"error": None, "result": res}] * 2, tmp_path)
    assert seen["y"] == ["realizations"] * 4
    # the three panels without a thesis mean say so; the dV panel has its line instead
    assert seen["t"][0] == [] and all(t == ["no thesis value of this quantity"]
                                      for t in seen["t"][1:])


def test_the_continuous_nrho_effort_in_si_has_its_unit() -> None:
    from proxops.report.html import unit_for_key

    # nrho run summary: control_effort_m2_s4 = (1/T) int u'u dt in (m/s^2)^2
    assert unit_for_key("control_effort_m2_s4") == "m²/s⁴"
    assert unit_for_key("control_effort_um2_s4") == "µm²/s⁴"
    assert unit_for_key("fuel_kg_total") == "kg"  # eros constellation: all satellites
    assert unit_for_key("days") == "days"  # e.g. config.days of an Eros run
    assert unit_for_key("s") == ""  # a bare suffix is still no unit


def test_a_list_of_records_in_a_summary_is_a_table_not_a_text_cell(tmp_path: Path) -> None:
    from proxops.report.html import build_report

    sats = [{"a0_km": 34, "inclination_deg": 45, "fuel_kg": 0.0037},
            {"a0_km": 36, "inclination_deg": 90, "fuel_kg": 0.0026}]
    text = build_report(tmp_path, "t", {"fuel_kg": 0.0063, "satellites": sats}).read_text()
    summary = text.split("<h2>Summary</h2>")[1].split("<h2>")[0]
    assert "satellites" not in summary and "fuel_kg" in summary
    assert "<h3>satellites (one row each; from the summary)</h3>" in text
    assert "<th>a0_km</th><th>inclination_deg</th><th>fuel_kg</th>" in text
    assert _cells(text, "36") == ["36", "90", "0.0026"]


@pytest.mark.parametrize("continuous, unit", [(False, "m/s"), (True, "(um/s^2)^2")])
def test_nrho_mc_panel_titles_give_the_mean_with_its_unit(tmp_path: Path, monkeypatch,
                                                          continuous, unit) -> None:
    from proxops.scenarios.nrho import figures as nf

    seen = {}
    monkeypatch.setattr(nf, "save_figure", lambda fig, path: seen.update(
        t=[ax.get_title() for ax in fig.axes]))
    key = "control_effort_um2_s4" if continuous else "dv_l1_m_s"
    bias = "additive_bias_l1_m_s2" if continuous else "additive_bias_l1_m_s"
    rows = [{"controller": c, key: v, bias: 1e-4, "los_satisfied": s}
            for c, v, s in (("robust", 0.5, True), ("robust", 0.7, True),
                            ("nominal", 0.4, False), ("nominal", 0.6, True))]
    nf.mc_figure(rows, tmp_path / "f.png", continuous=continuous)
    assert seen["t"] == [f"robust: 100 % satisfied, mean 0.6 {unit}",
                         f"nominal: 50 % satisfied, mean 0.5 {unit}"]


def test_an_archived_folder_with_only_parquet_gets_its_case_table(tmp_path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from proxops.cli.study_reports import write_study_report

    folder = tmp_path / "nrho-mc-archive"
    folder.mkdir()
    (folder / "study_summary.json").write_text(json.dumps(
        {"runs": 2, "failed": 0, "robust": {"los_satisfied_pct": 100.0},
         "nominal": {"los_satisfied_pct": 50.0}}))
    pq.write_table(pa.table({"case_index": [0, 1], "error": [None, None], "wall_s": [1.0, 2.0],
                             "param.seed": [1000, 1001],
                             "result.robust.dv_l1_m_s": [0.51, 0.49]}),
                   folder / "campaign.parquet")
    text = write_study_report("nrho-mc", folder, actuation="impulsive",
                              command="proxops sweep nrho-mc --runs 2",
                              rebuilt="Rebuilt by hand.").read_text()
    assert _cells(text, "1")[:5] == ["1", "1001", "", "2", "0.49"]
    about = text.split("<h2>About this report</h2>")[1].split("<h2>")[0]
    assert "Rebuilt by hand." in about and "archived files" in about
    assert text.index("About this report") < text.index("This run beside the seed")
    assert "<code>proxops sweep nrho-mc --runs 2</code>" in text


def test_nrho_location_report_compares_the_perilune_over_apolune_ratio() -> None:
    from proxops.cli.study_reports import nrho_location_comparison

    rows = {r["quantity"]: r for r in nrho_location_comparison(
        {"ratio_l1_perilune_over_apolune": 2.64, "ratio_l2_perilune_over_apolune": 2.08})}
    # thesis Sec. 4.5.1: the perilune consumption "doubles the one for the apolune"
    assert rows["dV ratio perilune / apolune, sum of L2 norms"]["run"] == 2.08
    assert rows["dV ratio perilune / apolune, sum of L1 norms"]["run"] == 2.64
    assert {r["seed (thesis)"] for r in rows.values()} == {2.0}


def test_roa_figure_title_names_the_simulated_length(tmp_path, monkeypatch) -> None:
    # `sweep ibs-roa --orbits 0.25` drew "Fig. 16: one orbit from ..." before (QA round 3)
    import proxops.report.figures as figures
    from proxops.scenarios.ibs_deorbit.sweep import roa_figure

    class Everywhere:  # a stand-in for the state polytope X
        def contains(self, pts):
            return np.ones(len(pts), dtype=bool)

    rec = {"params": {"plane": "XY"}, "error": None,
           "result": {"x": [[1.5, 0.0, 0.0], [0.1, 0.2, 0.0]], "converged": True,
                      "feasible_from_start": True}}
    titles = []
    real_save = figures.save_figure
    monkeypatch.setattr(figures, "save_figure",
                        lambda fig, path: (titles.append(fig._suptitle.get_text()),
                                           real_save(fig, path))[1])
    roa_figure([rec], Everywhere(), tmp_path / "a.png", orbits=0.25)
    roa_figure([rec], Everywhere(), tmp_path / "b.png")
    assert titles[0].startswith("Fig. 16: 0.25 orbits from 1.5 m offsets")
    assert titles[1].startswith("Fig. 16: one orbit from 1.5 m offsets")
