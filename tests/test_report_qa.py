"""What a first-time user reads in a report: which command and configuration produced it,
which figure files it embeds, labelled axes and honest figure titles (QA round).

The checks compare the report against the files on disk and the figures against the data
handed to them, never against the functions' own output.
"""

from __future__ import annotations

import base64
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from proxops.report import html as report_html
from proxops.report.figures import figure_context
from proxops.report.html import build_report, invocation, set_invocation

_IMG = re.compile(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"')
_FIGFILE = re.compile(r'<code class="figfile">([^<]+)</code>')


@pytest.fixture()
def folder(tmp_path: Path) -> Path:
    d = tmp_path / "run"
    for name in ("a_first", "b_second"):
        with figure_context(d / "figures" / f"{name}.png") as (_, ax):
            ax.plot([0, 1], [1, 0] if name == "a_first" else [0, 1])
            ax.set(xlabel="time [s]", ylabel="x [m]")
    (d / "config.toml").write_text('name = "a <b> & c"\n[run]\ndays = 0.05\n')
    return d


@pytest.fixture(autouse=True)
def _no_recorded_command():
    set_invocation(None)
    yield
    set_invocation(None)


def test_report_names_each_embedded_figure_file_and_it_is_that_file(folder: Path) -> None:
    path = build_report(folder, "t", {"a_s": 1.0})
    text = path.read_text()
    images = _IMG.findall(text)
    names = _FIGFILE.findall(text)
    assert names == ["figures/a_first.png", "figures/b_second.png"]
    assert len(images) == len(names)
    for name, data in zip(names, images, strict=True):
        # the named file exists beside the report and holds exactly the embedded bytes
        assert (folder / name).is_file()
        assert base64.b64decode(data) == (folder / name).read_bytes()


def test_report_states_the_command_and_embeds_the_config(folder: Path) -> None:
    set_invocation(["run", "ibs-deorbit", "--days", "0.05", "--out", "my dir"])
    text = build_report(folder, "t", {"a_s": 1.0}).read_text()
    # shell-quoted, so the line can be pasted back into a shell
    assert invocation() == "proxops run ibs-deorbit --days 0.05 --out 'my dir'"
    assert text.count("proxops run ibs-deorbit --days 0.05 --out &#x27;my dir&#x27;") == 2
    assert "<h2>Provenance</h2>" in text
    cfg = re.search(r'<pre class="config">(.*?)</pre>', text, re.S)
    assert cfg is not None
    import html

    # the embedded text is the file's, escaped, and parses back to the same table
    embedded = html.unescape(cfg.group(1))
    assert embedded == (folder / "config.toml").read_text()
    assert tomllib.loads(embedded) == {"name": "a <b> & c", "run": {"days": 0.05}}
    assert "a <b>" not in text  # escaped, not markup


def test_report_without_a_command_says_so(folder: Path, monkeypatch) -> None:
    (folder / "config.toml").unlink()
    monkeypatch.setattr(report_html, "CONFIG_EMBED_MAX_CHARS", 10)
    text = build_report(folder, "t", {}).read_text()
    assert "command: not recorded" in text and 'class="config"' not in text
    # an explicit command wins over the recorded one; a long config is cut, and says so
    set_invocation(["run", "x"])
    (folder / "config.toml").write_text("k = 1\n" * 10)
    text = build_report(folder, "t", {}, command="proxops run y").read_text()
    assert "proxops run y" in text and "proxops run x" not in text
    assert "truncated" in text


def test_cli_main_records_its_command_line(tmp_path: Path, capsys) -> None:
    from proxops.cli import main

    argv = ["run", "hovering", "--config", str(tmp_path / "missing.toml"), "--out",
            str(tmp_path / "o")]
    code = main(argv)
    assert code == 2  # the missing file is a user error, but the command was recorded first
    assert invocation() == "proxops " + " ".join(argv)
    capsys.readouterr()


def _ibs_series(minutes: float, fire_at_min: float | None) -> dict[str, np.ndarray]:
    """A synthetic IBS record at 2-min control instants (only its shape matters here)."""
    t_min = np.arange(0.0, minutes, 2.0)
    n = t_min.size
    on_z = np.zeros(n)
    if fire_at_min is not None:
        on_z[np.argmin(np.abs(t_min - fire_at_min))] = 0.5
    return {
        "t_days": t_min / 1440.0, "altitude_km": 840.0 + np.sin(t_min / 16.0),
        "mean_altitude_km": np.full(n, 840.0), "beam_force": np.full(n, 0.16),
        "x": np.zeros((n, 6)), "on_time_x": np.ones(n), "on_time_z": on_z,
        "u": np.zeros((n, 3)), "target_rate_deg_s": np.full(n, 0.2),
        "fuel_ion_kg": np.linspace(0, 1, n), "fuel_cg_radial_kg": np.zeros(n),
        "fuel_cg_out_of_plane_kg": np.zeros(n),
    }


def _capture_ibs_figures(monkeypatch, ts, tmp_path: Path) -> list:
    """The five figures as drawn (the PNG rendering itself is skipped: it is not checked)."""
    from proxops.scenarios.ibs_deorbit import figures as ibs_figures

    figs = []

    def keep(fig, path, **kw):
        figs.append(fig)
        return Path(path)

    monkeypatch.setattr(ibs_figures, "save_figure", keep)
    paths = ibs_figures.mission_figures(ts, tmp_path / "figs")
    assert len(paths) == len(figs) == 5
    return figs


@pytest.mark.parametrize(("minutes", "fire_at"), [(72.0, 30.0), (2000.0, 1000.0),
                                                  (72.0, None)])
def test_ibs_fig13_title_states_the_window_it_shows(minutes, fire_at, monkeypatch,
                                                    tmp_path) -> None:
    ts = _ibs_series(minutes, fire_at)
    figs = _capture_ibs_figures(monkeypatch, ts, tmp_path)
    fig13 = figs[2]
    ax0 = fig13.axes[0]
    x = ax0.lines[0].get_xdata()
    shown = float(np.max(x) - np.min(x))  # the span actually plotted [min]
    title = ax0.get_title()
    assert f"over {shown:.0f} min" in title and "paper: 500 min" in title
    assert ("around an out-of-plane firing" in title) == (fire_at is not None)
    if minutes > 600:  # a long run shows the paper's 500-min window
        assert shown == pytest.approx(500.0, abs=2.0)


def test_ibs_figures_label_every_axis_with_a_unit_and_no_empty_legend_entry(
        monkeypatch, tmp_path) -> None:
    figs = _capture_ibs_figures(monkeypatch, _ibs_series(72.0, 30.0), tmp_path)
    for fig in figs:
        for ax in fig.axes:
            assert re.search(r"\[.+\]", ax.get_ylabel()), (ax.get_title(), ax.get_ylabel())
            if ax.get_legend() is not None:  # every legend entry has something drawn
                labelled = [a.get_label() for a in (*ax.lines, *ax.collections)
                            if not a.get_label().startswith("_")]
                entries = [t.get_text() for t in ax.get_legend().get_texts()]
                assert entries == labelled
                for artist in ax.lines:
                    if not artist.get_label().startswith("_"):
                        assert len(artist.get_xdata()) > 0, artist.get_label()
        bottom = fig.axes[-1] if len(fig.axes) > 1 and fig.axes[0].get_xlabel() == "" \
            else fig.axes[0]
        assert re.search(r"\[.+\]", bottom.get_xlabel())


# keys the systems' summaries write, with the unit a GNC engineer reads them in (by hand,
# from the code that computes them); the shorter suffix must not win (``_deg_h`` is not hours)
_KEY_UNITS = [
    ("gyro_bias_error_deg_h", "deg/h"), ("gyro_bias_error_daily_deg_h", "deg/h"),
    ("cpu_s_per_day", "s/day"), ("drag_feedforward_m_per_s2", "m/s²"),
    ("nlp_peak_torque_nm", "N·m"), ("rw_peak_momentum_nms", "N·m·s"),
    ("control_effort_um2_s4", "µm²/s⁴"), ("torque_mean_mNm", "mN·m"), ("dv_l1_m_s", "m/s"),
    ("max_target_rate_deg_s", "deg/s"), ("convergence_time_h", "h"), ("wall_s", "s"),
    ("simulated_days", "days"), ("peak_rss_mib", "MiB"),
]


@pytest.mark.parametrize(("key", "unit"), _KEY_UNITS)
def test_summary_keys_get_their_physical_unit(key: str, unit: str) -> None:
    from proxops.report.html import unit_for_key

    assert unit_for_key(key) == unit


def test_console_summary_lines_match_the_report_table(tmp_path: Path, capsys) -> None:
    from proxops.cli.common import print_summary

    summary = {"dv_l1_m_s": 0.4790286886050319, "gyro_bias_error_deg_h": 0.26244,
               "los_satisfied": True, "error": None, "qp_infeasible": 0,
               "rw_peak_momentum_nms": {"lp_converted": 5.692681473883597, "nlp": 0.96}}
    print_summary(summary, ["dv_l1_m_s", "gyro_bias_error_deg_h", "absent_key",
                            "los_satisfied", "error", "qp_infeasible",
                            "rw_peak_momentum_nms"], 24)
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"{'dv_l1_m_s':24s} 0.479029 m/s",
                     f"{'gyro_bias_error_deg_h':24s} 0.26244 deg/h",
                     f"{'los_satisfied':24s} true",  # error None: no line (round 2)
                     f"{'qp_infeasible':24s} 0",
                     f"{'rw_peak_momentum_nms':24s} lp_converted=5.69268, nlp=0.96 N·m·s"]
    text = build_report(tmp_path, "t", summary).read_text()
    # the same value and unit in the report's summary table
    assert ('<td>dv_l1_m_s</td><td class="num">0.479029</td><td class="unit">m/s</td>'
            in text)
    assert ('<td>gyro_bias_error_deg_h</td><td class="num">0.26244</td>'
            '<td class="unit">deg/h</td>' in text)


def test_ibs_report_captions_name_the_papers_figure(tmp_path: Path) -> None:
    from proxops.scenarios.ibs_deorbit import figures as ibs_figures

    names = [tmp_path / f"{stem}.png" for stem in
             ("fig11_altitude_force", "fig12_relative", "fig13_controls", "fig14_rate",
              "fig15_fuel", "extra_plot")]
    pairs = ibs_figures.captioned(names)
    assert [p for p, _ in pairs] == names
    for path, caption in pairs[:5]:
        number = re.match(r"fig(\d+)_", path.stem).group(1)
        assert f"paper Fig. {number}" in caption
    assert pairs[5][1] == "extra plot"


def _capture(monkeypatch, module) -> list:
    figs: list = []

    def keep(fig, path, **kw):
        figs.append(fig)
        return Path(path)

    monkeypatch.setattr(module, "save_figure", keep)
    return figs


def test_rendezvous_wheel_figure_names_the_curves_it_clips(monkeypatch, tmp_path) -> None:
    from proxops.scenarios.rendezvous import figures as rdv_figures

    figs = _capture(monkeypatch, rdv_figures)
    t = np.linspace(0.0, 900.0, 200)
    small = (0.5 * np.sin(t[:, None] / 100.0 + np.arange(3)), 0.01 * np.ones((200, 3)))
    big_h = np.zeros((200, 3))
    big_h[150, 2] = -5.6927  # off the +-3 h_max axis
    series = {"LP converted": (big_h, 0.01 * np.ones((200, 3))), "NLP": small}
    rdv_figures.wheels_figure(t, series, 1.0, 0.05, tmp_path / "w.png", "t")
    ax_h, ax_hd = figs[0].axes
    notes_h = " ".join(x.get_text() for x in ax_h.texts)
    assert "off scale: LP converted peak 5.69 N m s" == notes_h
    assert ax_h.get_ylim() == (-3.0, 3.0)  # the thesis's scale is kept
    assert not ax_hd.texts  # nothing leaves the torque axis
    assert re.search(r"\[.+\]", ax_h.get_ylabel()) and re.search(r"\[.+\]", ax_hd.get_ylabel())


def test_rendezvous_impulse_axes_carry_their_unit(monkeypatch, tmp_path) -> None:
    from proxops.scenarios.rendezvous import figures as rdv_figures

    figs = _capture(monkeypatch, rdv_figures)
    nodes = np.arange(0.0, 900.0, 45.0)
    dv = np.abs(np.random.default_rng(0).normal(size=(2, nodes.size)))
    rdv_figures.impulses_figure(nodes, dv, dv, tmp_path / "i.png", "t")
    for k, ax in enumerate(figs[0].axes):
        assert ax.get_ylabel() == f"thruster #{k + 1}\ndV_p [m/s]"
    assert figs[0].axes[-1].get_xlabel() == "time [min]"


@pytest.mark.parametrize(("days", "heading", "span_h"), [(14.0, "run: last 2 days", 48.0),
                                                         (0.1, "run: last 0.34 h", 2.4 / 7)])
def test_eros_navigation_table_states_units_statistic_and_its_window(days, heading,
                                                                     span_h) -> None:
    from proxops.scenarios.eros import results as eros_results

    m = {k: (1.0, 2.0, 3.0, 4.0) for k in eros_results.THESIS if k != "final_pct"}
    rows = eros_results._table_rows(m, days)
    assert all(r["unit"] and r["statistic"] for r in rows)
    by = {r["quantity"]: r for r in rows}
    assert by["total"]["unit"] == "m" and by["total"]["statistic"] == "mean / max"
    assert by["yaw"]["unit"] == "deg" and by["gyro_2"]["unit"] == "deg/h"
    assert by["range"]["statistic"] == "bias / 1-sigma"
    assert heading in rows[0] and f"run: all {days:g} days" in rows[0]
    assert rows[0][heading] == "3 / 4"  # the tail columns of the metrics
    # the heading's span is the one the metrics' second window really covers
    t = np.arange(0.0, days * 86400.0 + 1.0, 1.0)
    _, tail = eros_results._windows(t, days)
    assert tail.sum() / 3600.0 == pytest.approx(span_h, rel=1e-3)


def test_ibs_console_fuel_line_does_not_round_small_shares_to_zero(capsys) -> None:
    from proxops.cli.ibs import _print_summary

    _print_summary({"status": "time-limit", "deorbit_days": None, "simulated_days": 0.05,
                    "final_altitude_km": 835.59, "control_instants": 36,
                    "control_instants_outside_X": 0, "qp_fallbacks": 0, "wall_s": 13.4,
                    "fuel_kg": {"total": 0.04238, "ion": 0.04131, "cg_radial": 0.0008447,
                                "cg_out_of_plane": 0.00022985}})
    out = capsys.readouterr().out
    assert "out-of-plane CGT 0.0002299" in out and "radial CGT 0.0008447" in out
    assert "fuel 0.04238 kg" in out


def test_a_real_run_report_names_its_command_config_and_figure_files(tmp_path, capsys) -> None:
    """``proxops run nrho`` (6 intervals, ~4 s): console lines with units, and a report that
    states the command, embeds the folder's config.toml and names each embedded PNG."""
    import html

    from proxops.cli import main

    cfg = tmp_path / "short.toml"
    cfg.write_text("[controller]\nn_intervals = 6\n")
    out = tmp_path / "run"
    argv = ["run", "nrho", "--config", str(cfg), "--controller", "nominal", "--seed", "2",
            "--out", str(out), "--quiet"]
    assert main(argv) == 0
    console = capsys.readouterr().out
    assert re.search(r"^dv_l1_m_s +\S+ m/s$", console, re.M)
    assert re.search(r"^terminal_position_error_m +\S+ m$", console, re.M)
    text = (out / "report.html").read_text()
    assert html.escape("proxops " + " ".join(argv)) in text
    cfg_html = re.search(r'<pre class="config">(.*?)</pre>', text, re.S)
    assert cfg_html and html.unescape(cfg_html.group(1)) == (out / "config.toml").read_text()
    names, images = _FIGFILE.findall(text), _IMG.findall(text)
    on_disk = sorted(p.relative_to(out).as_posix() for p in (out / "figures").glob("*.png"))
    assert sorted(names) == on_disk and len(images) == len(names) >= 3
    for name, data in zip(names, images, strict=True):
        assert base64.b64decode(data) == (out / name).read_bytes()


def test_a_bound_in_metres_says_so(capsys) -> None:
    """``run eros-navigation --radius`` is in metres (``run eros --a0-km`` in km): a value
    typed in km is refused with the unit of the bound, before any work."""
    from proxops.cli import main

    assert main(["run", "eros-navigation", "--radius", "34"]) == 2
    assert "--radius = 34.0: must lie in [20000, 200000] m" in capsys.readouterr().err


def test_eros_innovation_histograms_label_both_axes(monkeypatch, tmp_path) -> None:
    from types import SimpleNamespace

    from proxops.scenarios.eros import results as eros_results

    figs = _capture(monkeypatch, eros_results)
    rng = np.random.default_rng(1)
    run = SimpleNamespace(orb_residuals={"pixel": rng.normal(size=(50, 2)),
                                         "range": rng.normal(size=50)},
                          att_residuals=rng.normal(size=(80, 6)) * 1e-6, star_scale=None)
    eros_results._fig_residuals(run, tmp_path / "r.png")
    for ax in figs[0].axes[::2]:  # the left column
        assert ax.get_ylabel() == "count"
    for ax in figs[0].axes:
        assert re.search(r"\[.+\]", ax.get_xlabel())


def test_eros_mpc_attitude_vectors_state_their_component_order(capsys) -> None:
    """The [.., .., ..] attitude entries are labelled [pitch, roll, yaw] in report and console,
    and column 0 is the one the summary's own ``pitch_mean_signed_deg`` (and the Fig. 6.11
    panel "pitch (about y_O)") is taken from."""
    from types import SimpleNamespace

    from proxops.cli.common import print_summary
    from proxops.scenarios.eros.mission import SUMMARY_UNITS, summarize

    n = 10
    euler = np.column_stack([np.full(n, -3.0), np.full(n, 0.2), np.full(n, 0.01)])
    log = SimpleNamespace(t=np.arange(n) * 36.0, radius=np.full(n, 34e3), u=np.zeros((n, 3)),
                          torque=np.zeros((n, 3)), euler=euler, orbit_qp_fail=0,
                          attitude_qp_fail=0, orbit_step_s=np.ones(n), attitude_step_s=np.ones(n),
                          truth_s=1.0)
    s = summarize(SimpleNamespace(a_ref_km=34.0), log)
    assert s["pitch_mean_signed_deg"] == -3.0 and s["attitude_error_mean_deg"][0] == 3.0
    for key in ("attitude_error_mean_deg", "attitude_error_max_deg"):
        assert SUMMARY_UNITS[key] == "deg [pitch, roll, yaw]"
    print_summary(s, ["attitude_error_mean_deg"], 26, SUMMARY_UNITS)
    assert capsys.readouterr().out.strip().endswith("[3, 0.2, 0.01] deg [pitch, roll, yaw]")


def test_ibs_report_units_name_the_state_components_and_not_minutes(tmp_path) -> None:
    from proxops.scenarios.ibs_deorbit.run import REPORT_UNITS

    summary = {"w_usage_max": [0.37, 0.12, 0.18, 0.25, 0.13, 0.17], "w_margin_min": 0.63,
               "nav_error_max_m_m_per_min": [0.01] * 6, "nav_error_usage_max": [0.3] * 6,
               "w_truth_usage_max": [0.04] * 6}
    text = build_report(tmp_path, "t", summary, units=REPORT_UNITS).read_text()
    units = dict(re.findall(r'<tr><td>([^<]+)</td><td[^>]*>[^<]*</td><td class="unit">([^<]*)'
                            r"</td></tr>", text))
    assert units["w_margin_min"] == ""  # a minimum, not minutes
    for key in ("w_usage_max", "w_truth_usage_max", "nav_error_usage_max",
                "nav_error_max_m_m_per_min"):
        assert units[key].endswith("[r, t, n, v_r, v_t, v_n]"), key
