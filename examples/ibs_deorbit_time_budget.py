"""Where the IBS deorbit time comes from: the Table 7 state's mean altitude and the spiral.

What it shows, with the Python API:

1. the osculating semi-major axis of the paper's Table 7 target state (843.4 km above R_E);
2. its average over the first orbit on the truth plant (J2 on, drag and beam off): 835.2 km,
   the short-period J2 terms; with J2 off the average is the osculating value;
3. the closed-form drag-free low-thrust spiral time t = m_T sqrt(mu) / F (a1^-1/2 - a0^-1/2)
   to 340 km from each start, to compare with the closed-loop mission's 167.67 days (the
   difference from the orbit-averaged start is the drag's share).

Run: ``python examples/ibs_deorbit_time_budget.py``.
"""

from __future__ import annotations

import math

import numpy as np

from proxops.astro.constants import DAY, MU_EARTH, R_EARTH
from proxops.astro.frames import lvlh_to_eci
from proxops.ibs import BeamGrid, full_impact_force
from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters
from proxops.sim.truth.ibs import IbsTruth, IbsTruthParameters, input_vector, pack_state


def _sma(r: np.ndarray, v: np.ndarray) -> float:
    return 1.0 / (2.0 / float(np.linalg.norm(r)) - float(v @ v) / MU_EARTH)


def spiral_days(h0_km: float, h1_km: float, force: float, mass: float) -> float:
    """Drag-free tangential low-thrust spiral time [days] between mean altitudes [km]."""
    a0, a1 = R_EARTH + 1e3 * h0_km, R_EARTH + 1e3 * h1_km
    return mass * math.sqrt(MU_EARTH) / force * (1 / math.sqrt(a1) - 1 / math.sqrt(a0)) / DAY


def main() -> dict[str, float]:
    p = IBSDeorbitParameters()
    r_t, v_t = np.array(p.r_t0_eci), np.array(p.v_t0_eci)
    a0 = _sma(r_t, v_t)
    grid = BeamGrid.accurate(p.n_alpha, p.n_beta, p.beam_parameters())
    period = 2.0 * math.pi * math.sqrt(a0**3 / MU_EARTH)
    k = round(period / p.t_c)
    out = {"osculating_km": (a0 - R_EARTH) / 1e3}
    for j2 in (True, False):
        truth = IbsTruth(IbsTruthParameters(use_drag=False, use_j2=j2), grid, rtol=1e-10)
        r_c, v_c = lvlh_to_eci(np.array(p.r_c0_tlvlh), np.zeros(3), r_t, v_t)
        y = pack_state(r_c, v_c, r_t, v_t, np.array(p.q_ib0), np.zeros(3), p.m_c0)
        samples = []
        for i in range(k):
            samples.append(_sma(y[6:9], y[9:12]))
            y = truth.propagate_vector(i * p.t_c, y, (i + 1) * p.t_c,
                                       input_vector(np.zeros(3), 0.0, 1.0, "off"))
        out["orbit_average_km" if j2 else "orbit_average_no_j2_km"] = (
            (float(np.mean(samples)) - R_EARTH) / 1e3)
    f = full_impact_force(p.beam_parameters())
    end = p.mission_end_altitude_km
    out["spiral_from_average_days"] = spiral_days(out["orbit_average_km"], end, f, p.m_t)
    out["spiral_from_osculating_days"] = spiral_days(out["osculating_km"], end, f, p.m_t)
    for key, val in out.items():
        print(f"{key:30s} {val:10.3f}")
    return out


if __name__ == "__main__":
    main()
