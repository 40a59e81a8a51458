"""examples/eros_insertion_table.py: Table 6.8 means and ratios from window metrics.

The expected numbers are written out by hand below (independent of the example's grouping
code); the thesis row is checked against the notes' Table 6.8 (notes ch. 6 Sec. 4.6).
"""

from __future__ import annotations

import json

import pytest

from example_module import load_example


def _write(path, recs):
    path.write_text("\n".join(json.dumps(r) for r in recs) + "\n")
    return path


def _rec(run, w, fuel, dr, dmax):
    return {"run": run, "from_days": w, "fuel_kg": fuel, "dR_mean_m": dr, "dR_max_m": dmax}


def test_means_and_ratios_by_hand(tmp_path):
    ex = load_example("eros_insertion_table")
    a = _write(tmp_path / "a.jsonl", [
        _rec("learning-i30-a33", 0.0, 0.10, 10.0, 100.0),
        _rec("learning-i30-a35", 0.0, 0.20, 30.0, 300.0),
        _rec("keplerian-i30-a33", 0.0, 0.30, 60.0, 600.0),
        _rec("keplerian-i30-a35", 0.0, 0.10, 100.0, 800.0),
        _rec("learning-i30-a33", 1.0, 0.05, 2.0, 4.0)])  # another window, one controller
    b = _write(tmp_path / "b.jsonl", [
        _rec("learning-i90-a34", 0.0, 0.40, 5.0, 7.0),
        _rec("keplerian-i90-a34", 0.0, 0.20, 50.0, 70.0),
        _rec("learning-i60-a34", 0.0, 9.0, 9.0, 9.0)])  # no Keplerian: not in the mean
    tab = ex.table(ex.read_lines([a, b]))
    e30 = tab[0.0]["per_inclination"][30.0]
    assert e30["learning"]["fuel_kg"] == pytest.approx(0.15)
    assert e30["learning"]["dR_mean_m"] == pytest.approx(20.0)
    assert e30["keplerian"]["dR_max_m"] == pytest.approx(700.0)
    assert e30["learning"]["a0_km"] == [33.0, 35.0]
    assert e30["dR_ratio"] == pytest.approx(80.0 / 20.0)
    assert e30["fuel_ratio"] == pytest.approx(0.15 / 0.20)
    assert "dR_ratio" not in tab[0.0]["per_inclination"][60.0]
    m = tab[0.0]["mean"]  # 30 and 90 deg only
    assert m["inclinations_deg"] == [30.0, 90.0]
    assert m["learning"]["dR_mean_m"] == pytest.approx((20.0 + 5.0) / 2)
    assert m["keplerian"]["fuel_kg"] == pytest.approx((0.20 + 0.20) / 2)
    assert m["dR_ratio"] == pytest.approx(65.0 / 12.5)
    assert "mean" not in tab[1.0]
    md = ex.markdown(tab)
    assert "| 0 | 30 | 33,35 |" in md and "| 0 | mean | 2 i0 |" in md
    # the thesis's five-inclination row: 798.87 / 207.52 m and 1.5270 / 1.4257 kg
    th = ex.thesis_row(None)
    assert th["dR_ratio"] == pytest.approx(798.87 / 207.52)
    assert th["fuel_ratio"] == pytest.approx(1.5270 / 1.4257)
    assert ex.thesis_row(90)["learning"]["dR_mean_m"] == 316.38


def test_bad_records_refused(tmp_path, capsys):
    ex = load_example("eros_insertion_table")
    bad = _write(tmp_path / "bad.jsonl", [_rec("free-i30-a33", 0.0, 1, 1, 1)])
    with pytest.raises(SystemExit):
        ex.main([str(bad)])
    assert "run = 'free-i30-a33'" in capsys.readouterr().err
    dup = _write(tmp_path / "dup.jsonl", [_rec("learning-i30-a33", 0.0, 1, 1, 1)] * 2)
    with pytest.raises(SystemExit):
        ex.main([str(dup)])
    assert "given twice" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        ex.main([str(tmp_path / "none.jsonl")])
    assert "no such file" in capsys.readouterr().err
