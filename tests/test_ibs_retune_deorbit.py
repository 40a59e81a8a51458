"""The mission's re-tuning schedule and its end (paper Sec. 4.5.3, Sec. 5), on a short descent.

The paper re-tunes the controller at 740 / 640 / 540 / 440 km with the chaser's current mass
and the mean motion of the current mean altitude, and ends at 340 km. The same logic is run
here on the paper's initial orbit (mean altitude 843.39 km) with the schedule moved below it
(re-tune 15 km down, end 16 km down: beyond the +-9 km J2 swing of the osculating semi-major
axis that the first, partial orbit-mean windows still show; the beam lowers the orbit
~6 km/day here, so this is ~2.6 simulated days): the mission must
re-tune once, at the first control instant whose orbit-mean altitude is at or below the
re-tune altitude, with the mass of the chaser at that instant and the mean motion
sqrt(mu / a^3) of that altitude, then end with status "deorbited".
"""

from __future__ import annotations

import math

import pytest

from proxops.astro.constants import DAY, MU_EARTH, R_EARTH
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission

START_KM = 843.3897  # (a - R_E) of paper Table 7's initial target state


def test_retune_schedule_and_deorbit():
    base = load_scenario(preset="quick")
    retune, end = START_KM - 15.0, START_KM - 16.0
    params = base.parameters.replace(initial_altitude_km=START_KM, retune_altitudes_km=(retune,),
                                     mission_end_altitude_km=end)
    scenario = type(base)(params, base.simulation, "short-descent").replace_simulation(
        max_days=8.0, checkpoint_days=0.0, record_every=10)
    mission = IbsMission(scenario)
    masses, alts = [], []
    while not mission.done():
        masses.append(float(mission.y[19]))
        mission.step()
        alts.append(mission.mean_altitude_km)
    s = mission.summary(0.0)
    assert s["status"] == "deorbited"
    assert s["deorbit_days"] == pytest.approx(mission.t / DAY) and 1.0 < s["deorbit_days"] < 8.0
    assert s["final_altitude_km"] <= end < alts[-2]
    first, second = s["retunes"]
    # the first tuning: at the orbit-mean altitude of the initial state (Table 7, 4 decimals)
    assert first["index"] == 0 and first["mean_altitude_km"] == pytest.approx(START_KM, abs=1e-4)
    assert first["chaser_mass_kg"] == params.m_c0
    # the re-tune: at the first instant at or below the re-tune altitude, with that mass
    k = next(i for i, a in enumerate(alts) if a <= retune)
    assert second["index"] == 1 and second["mean_altitude_km"] == pytest.approx(alts[k])
    assert alts[k - 1] > retune >= second["mean_altitude_km"]
    assert second["chaser_mass_kg"] == pytest.approx(masses[k + 1], rel=1e-12)
    assert second["chaser_mass_kg"] < params.m_c0  # the ion engine has burnt propellant
    assert second["t_days"] == pytest.approx((k + 1) * params.t_c / DAY)
    # the model's mean motion is that of the re-tune altitude (closed form, SI)
    n = mission.tuning.design.model.n / params.time_unit
    assert n == pytest.approx(math.sqrt(MU_EARTH / (R_EARTH + 1e3 * alts[k]) ** 3), rel=1e-9)
    assert mission.tuning.index == 1 and mission.tuning.m_c == second["chaser_mass_kg"]
