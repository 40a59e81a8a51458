"""Closed loop on the nonlinear J2 + drag truth with the thesis scenario (Sec. 5.6.1)."""

import numpy as np

from proxops.astro.elements import Elements
from proxops.astro.relative import LeaderOrbit
from proxops.control.impulsive import (
    EventBasedConfig,
    EventBasedController,
    HoverBox,
    ImpulseLimits,
    simulate_truth,
)
from proxops.sim.truth import HoverTruth


def test_event_based_hovering_on_nonlinear_truth():
    truth = HoverTruth()  # thesis mu, J2, R; B = 139.8 (leader) / 175.9 kg/m^2; US76 density
    orbit = LeaderOrbit.from_perigee_altitude(650e3, 0.004, r_e=truth.params.r_earth,
                                              mu=truth.params.mu)
    el = Elements(orbit.a, orbit.e, np.radians(98.0), 0.0, 0.0, 0.0)
    y0 = truth.initial_state(el, np.array([400.0, 300.0, -40.0, 0.0, 0.0, 0.0]))
    box = HoverBox.thesis()
    lim = ImpulseLimits(1e-3, 0.1)
    ctrl = EventBasedController(orbit, box, lim, EventBasedConfig.nominal())
    run = simulate_truth(ctrl, truth, y0, 3.0, box)
    # approach by the global stable controller (Algorithm 7), then hovering
    assert ctrl.counts["global_calls"] >= 1
    t0 = run.hovering_start()
    assert t0 is not None and t0 < 1.5 * orbit.period
    assert run.fraction_in_box_after(t0) >= 0.98
    for _, _, dv, _ in run.impulses:
        assert np.linalg.norm(dv) <= lim.dv_max * (1 + 1e-9)
        assert np.linalg.norm(dv) >= lim.dv_min * (1 - 1e-9)
    hover = run.impulses_after(t0)
    assert all(m in ("in_plane", "out_of_plane", "coupled") for *_, m in hover)
    assert run.cpu_time > 0
