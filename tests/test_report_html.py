"""Self-contained HTML report and figure helpers."""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest

from proxops.report.figures import figure_context, new_figure, plot_series, save_figure
from proxops.report.html import build_report, format_value, unit_for_key
from proxops.sim.results import RunFolder
from proxops.validation import InputError

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture()
def run_with_figures(tmp_path) -> RunFolder:
    run = RunFolder(tmp_path / "run")
    t = np.linspace(0.0, 165 * 86400.0, 200)
    with figure_context(run.figure_path("altitude")) as (_, ax):
        ax.plot(t / 86400.0, 500.0 - t / 86400.0)
        ax.set(xlabel="time [days]", ylabel="altitude [km]")
    data = {"t": t, "x": np.column_stack([np.sin(t), np.cos(t), t * 0]), "u": np.cos(t)}
    plot_series(data, "t", ["x", ["u"]], run.figure_path("state"), x_scale=1 / 86400.0,
                xlabel="time [days]")
    return run


def test_figures_are_png(run_with_figures) -> None:
    figs = run_with_figures.figures()
    assert [p.name for p in figs] == ["altitude.png", "state.png"]
    assert all(p.read_bytes().startswith(PNG_MAGIC) for p in figs)


def test_report_is_self_contained(run_with_figures) -> None:
    run = run_with_figures
    summary = {"deorbit_time_days": 101.25, "fuel_used_kg": 12.5, "min_range_m": 15.2,
               "qp_time_max_s": 0.0042, "success_pct": 98.0, "dv_m_s": 3.3, "n_steps": 120000,
               "note": "<script>alert(1)</script>", "missing": None, "nested": {"rms_km": 0.5}}
    sections = [("Method", "The **robust MPC** runs every `120 s`.\n\n- one\n- two\n\n"
                           "```\ncode <x>\n```"),
                ("Raw", "<p>raw <em>html</em></p>")]
    tables = [("cases", [{"case_index": 0, "error": None, "mass_kg": 1.0},
                         {"case_index": 1, "error": "ValueError: bad", "mass_kg": 2.0}]),
              ("columns", {"a": np.arange(3), "b": ["x", "y", "z"]})]
    path = build_report(run, "IBS deorbit", summary, figures=None, sections=sections,
                        tables=tables)
    assert path == run.report_path and path.exists()
    html = path.read_text()
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    assert len(images) == 2
    assert all(base64.b64decode(img).startswith(PNG_MAGIC) for img in images)
    assert "http://" not in html and "https://" not in html
    assert "<script" not in html and "&lt;script&gt;" in html
    for text in ("101.25", "12.5", "120000", "0.0042", "98", "3.3", "rms_km", "0.5"):
        assert text in html
    for unit in ("<td class=\"unit\">days</td>", "<td class=\"unit\">kg</td>",
                 "<td class=\"unit\">m</td>", "<td class=\"unit\">s</td>",
                 "<td class=\"unit\">%</td>", "<td class=\"unit\">m/s</td>",
                 "<td class=\"unit\">km</td>"):
        assert unit in html
    assert "<strong>robust MPC</strong>" in html and "<code>120 s</code>" in html
    assert "<li>two</li>" in html and "code &lt;x&gt;" in html and "<em>html</em>" in html
    assert 'class="error"' in html and "ValueError: bad" in html


def test_explicit_figures_and_errors(run_with_figures, tmp_path) -> None:
    run = run_with_figures
    path = build_report(tmp_path / "other", "t", {"a_s": 1.0},
                        figures=[(run.figure_path("state"), "the state")])
    html = path.read_text()
    assert html.count("data:image/png;base64,") == 1 and "the state" in html
    with pytest.raises(InputError):
        build_report(tmp_path, "t", {}, figures=["nope.png"])
    with pytest.raises(InputError):
        build_report(tmp_path, "t", [1, 2])


def test_units_and_formatting() -> None:
    assert unit_for_key("dv_m_s") == "m/s" and unit_for_key("t_s") == "s"
    assert unit_for_key("acc_m_s2") == "m/s²" and unit_for_key("mass_kg") == "kg"
    assert unit_for_key("n_steps") == "" and unit_for_key("_s") == ""
    assert unit_for_key("torque_mean_mNm") == "mN·m"
    assert unit_for_key("x", {"x": "furlong"}) == "furlong"
    assert format_value(1 / 3) == "0.333333" and format_value(np.float32("nan")) == "NaN"
    assert format_value(None) == "n/a" and format_value(np.arange(10)).endswith(", ...]")


def test_save_figure_without_pyplot_state(tmp_path) -> None:
    fig, ax = new_figure()
    ax.plot([0, 1], [1, 0])
    out = save_figure(fig, tmp_path / "noext")
    assert out.suffix == ".png" and out.read_bytes().startswith(PNG_MAGIC)
    with pytest.raises(ZeroDivisionError), figure_context(tmp_path / "fail.png"):
        _ = 1 / 0
    assert not (tmp_path / "fail.png").exists()
