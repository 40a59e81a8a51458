"""examples/eros_fusion_bias.py on a constellation whose answer is known.

Independent reference: a fusion simulated here by hand, in which satellite ι's filter moves
the fused prior F towards its own value b_ι by the fraction g_ι each period,
m_ι,k+1 = F_k + g_ι (b_ι - F_k) (+ noise), with fixed 1-sigma. Then the fitted pull
d = α + β F has β = -g_ι and attractor b_ι, the fused error settles at
Σ w g b / Σ w g, and the satellites' pushes add up to the fused change.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location(
    "eros_fusion_bias", Path(__file__).parents[1] / "examples" / "eros_fusion_bias.py")
fb = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fb)


def _write_run(folder: Path, noise: float, n_f: int = 400) -> dict:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from proxops.astro.smallbody.eros import ErosModel

    c = ErosModel().gravity.S[2, 2]
    b = np.array([6.0, -2.0, 1.0])  # attractors [% of |C|]
    g = np.array([0.02, 0.05, 0.01])  # pull per period
    sig = np.array([1.0, 2.0, 0.5])  # 1-sigma [% of |C|], fixed
    w = sig**-2 / (sig**-2).sum()
    rng = np.random.default_rng(1)
    e = np.empty((n_f, 3))
    F = 30.0  # a common prior 30 % off
    e[0] = F
    for k in range(1, n_f):
        F_prev = float(w @ e[k - 1])
        e[k] = F_prev + g * (b - F_prev) + noise * rng.standard_normal(3)
    folder.mkdir()
    t = np.arange(n_f) * 360.0
    pq.write_table(pa.table({
        "t_s": np.repeat(t, 3), "satellite": np.tile(np.arange(3), n_f),
        "S22": (c + e * abs(c) / 100).ravel(),
        "S22_sigma": np.tile(sig * abs(c) / 100, n_f)}), folder / "fusion_inputs.parquet")
    (folder / "summary.json").write_text(json.dumps({"satellites": [
        {"a0_km": a, "inclination_deg": i} for a, i in ((31, 15), (33, 45), (35, 75))]}))
    return {"e": e, "w": w, "b": b, "g": g, "sig": sig, "t_d": t / 86400.0}


def test_pulls_and_fixed_point_are_recovered(tmp_path):
    ref = _write_run(tmp_path / "run", noise=0.0, n_f=1000)
    res = fb.main([str(tmp_path / "run"), "--at-days", "0.5,1.5",
                   "--figure", str(tmp_path / "f.png"), "--json", str(tmp_path / "o.json")])
    assert (tmp_path / "f.png").stat().st_size > 0
    assert json.loads((tmp_path / "o.json").read_text())["windows"][1]["to_days"] == (
        pytest.approx(ref["t_d"][np.argmin(np.abs(ref["t_d"] - 1.5))]))
    fused = ref["e"] @ ref["w"]
    at = res["at"][1]
    k = int(np.argmin(np.abs(ref["t_d"] - 1.5)))
    assert at["fused_error_pct"] == pytest.approx(fused[k], rel=1e-9)
    assert at["ivw_independent_sigma_pct"] == pytest.approx((ref["sig"] ** -2).sum() ** -0.5)
    assert [s["weight"] for s in at["satellites"]] == pytest.approx(ref["w"])
    assert sum(s["contribution_pp"] for s in at["satellites"]) == pytest.approx(fused[k])
    assert at["satellites"][0]["a0_km"] == 31 and at["satellites"][2]["inclination_deg"] == 75
    for win in res["windows"]:
        assert win["push_sum_pp"] == pytest.approx(win["fused_change_pp"], abs=1e-9)
        for f, b, g in zip(win["pull_fits"], ref["b"], ref["g"]):
            assert f["beta"] == pytest.approx(-g, rel=1e-6)
            assert f["attractor_pct"] == pytest.approx(b, rel=1e-6)
            assert f["r2"] == pytest.approx(1.0)  # noise-free: the pull is the whole update
        star = (ref["w"] * ref["g"]) @ ref["b"] / (ref["w"] @ ref["g"])
        assert win["predicted_fixed_point_pct"] == pytest.approx(star, rel=1e-6)
    # and the fused error does go there (30 % -> the fixed point, 1.86 %)
    assert fused[-1] == pytest.approx(star, abs=0.05)


def test_noise_leaves_the_decomposition_exact_and_the_updates_uncorrelated(tmp_path):
    ref = _write_run(tmp_path / "run", noise=0.3, n_f=2000)
    res = fb.main([str(tmp_path / "run"), "--at-days", "2,8"])
    win = res["windows"][1]  # days 2-8: settled, the updates are the independent noise
    assert win["push_sum_pp"] == pytest.approx(win["fused_change_pp"], abs=1e-9)
    assert abs(win["update_correlation_mean"]) < 0.1
    assert all(f["r2"] < 0.5 for f in win["pull_fits"])  # settled: the noise dominates
    assert win["fused_min_max_pct"][0] <= win["fused_mean_pct"] <= win["fused_min_max_pct"][1]
    # settled, F - F* is the AR(1) F_k = (1 - Σ w g) F_k-1 + Σ w n: its stationary sd
    a = 1.0 - ref["w"] @ ref["g"]
    sd = 0.3 * np.sqrt(ref["w"] @ ref["w"]) / np.sqrt(1.0 - a**2)
    assert win["fused_sd_pp"] == pytest.approx(sd, rel=0.35)
    star = (ref["w"] * ref["g"]) @ ref["b"] / (ref["w"] @ ref["g"])
    assert win["predicted_fixed_point_pct"] == pytest.approx(star, abs=0.5)


def test_bad_input_is_refused_with_the_field(tmp_path, capsys):
    with pytest.raises(SystemExit, match=r"fusion_inputs\.parquet"):
        fb.main([str(tmp_path)])
    _write_run(tmp_path / "run", noise=0.0, n_f=20)
    with pytest.raises(SystemExit, match="--at-days"):
        fb.main([str(tmp_path / "run"), "--at-days", "one"])
    with pytest.raises(SystemExit, match="coef = X99"):
        fb.main([str(tmp_path / "run"), "--coef", "X99"])
