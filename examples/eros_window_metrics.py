"""Orbit metrics of `proxops run eros` result folders over a time window (thesis Table 6.8).

With an orbit-insertion error (a0 != ă) the first hours are a transient common to both
controllers; the thesis's separation (learning 207.52 m vs non-learning 798.87 m, Table 6.8)
is a property of the days after it.

What it shows: per run folder and over t in
[from_days, end], ΔR mean and max (|r| - ă, as (6.61)) and the fuel m0 / (g0 Isp) Σ ||u|| Δt
(6.60), read from ``timeseries.parquet`` (one sample per 36 s).

    python examples/eros_window_metrics.py RUN_DIR [RUN_DIR ...] [--from-days D] [--a-ref-km A]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

M0, G0, ISP = 1000.0, 9.8066, 2900.0


def window_metrics(run_dir: str | Path, from_days: float = 0.5, a_ref_km: float = 34.0
                   ) -> dict[str, float]:
    """ΔR mean / max [m] and fuel [kg] of one run over t >= ``from_days``."""
    from proxops.sim.recorder import read_parquet

    d = read_parquet(Path(run_dir) / "timeseries.parquet")
    t, r, u = np.asarray(d["t"]), np.asarray(d["radius"]), np.asarray(d["u_O"])
    sel = t >= from_days * 86400.0 - 1e-6
    if not sel.any():
        raise ValueError(f"from_days = {from_days}: after the end of {run_dir}")
    dR = np.abs(r[sel] - a_ref_km * 1e3)  # (6.61)
    dt = float(np.median(np.diff(t)))
    return {"run": Path(run_dir).name, "from_days": from_days,
            "dR_mean_m": float(dR.mean()), "dR_max_m": float(dR.max()),
            "fuel_kg": M0 / (G0 * ISP) * dt * float(np.linalg.norm(u[sel], axis=1).sum())}


def main(argv: list[str] | None = None) -> None:
    """Parse the command line and print one JSON line of window metrics per run folder."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", help="proxops run eros result folders")
    p.add_argument("--from-days", type=float, default=0.5, help="window start [days] (0.5)")
    p.add_argument("--a-ref-km", type=float, default=34.0, help="reference radius ă [km] (34)")
    a = p.parse_args(argv)
    bad = [r for r in a.runs if not (Path(r) / "timeseries.parquet").is_file()]
    if bad:
        p.error(f"runs = {bad[0]}: has no timeseries.parquet")
    if not (np.isfinite(a.from_days) and a.from_days >= 0):
        p.error(f"--from-days = {a.from_days}: must be a finite number >= 0")
    for run in a.runs:
        print(json.dumps(window_metrics(run, a.from_days, a.a_ref_km)))


if __name__ == "__main__":
    main()
