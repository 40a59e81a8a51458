"""Independent constraint check of a rendezvous plan (thesis ch. 3, NLP (3.27)).

What it shows: every constraint of the flatness NLP evaluated densely on a planned trajectory
(a ``plan_nlp.npz`` of a run folder), not at the planner's own sample instants: the LOS cone
along the trajectory from a SciPy integration of the linear Tschauner-Hempel equations (2.31)
with the anomaly integrated alongside (independent of the Yamanaka-Ankersen STM the planner
uses), the terminal state after the last impulse, the thruster bounds, and the wheel momentum
and torque of the attitude spline (3.13)-(3.14) every ``--rw-step`` seconds. Also the plan's
margins that a rule refusing a thruster set could use (docs/RESULTS.md, seventh session):
whether the thruster directions span space, the fraction of the dense wheel grid within 1% of
a momentum or torque limit, and the largest MRP norm of the spline (a norm above 1 is a
rotation above 180 deg; the far singularity of the MRP is at infinity). The cone margin is
printed twice: on the dense grid (``los_min_margin_m``) and at the planner's own LOS instants
(``los_min_margin_at_samples_m``); their difference is what the arcs dip between the samples
(the ``[mpc] los_intersample_margin`` option closes it, docs/RESULTS.md).

    python examples/rendezvous_check_plan.py --vehicle cargo \
        --plan results/rendezvous-cargo/plan_nlp.npz [--config FILE] [--los-step 0.5]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from scipy.integrate import solve_ivp

from proxops.astro.reaction_wheels import wheel_momentum_point, wheel_torque_point
from proxops.scenarios.rendezvous import load_scenario
from proxops.scenarios.rendezvous.run import plan_from_file


def _th_rhs(orbit):
    """Linear Tschauner-Hempel (2.31) in thesis LVLH, state (x, y, z, vx, vy, vz, nu)."""
    mu, p, e = orbit.mu, orbit.p, orbit.e

    def f(t, y):
        x, yy, z, vx, vy, vz, nu = y
        rho = 1.0 + e * math.cos(nu)
        nd = orbit.k2 * rho**2
        ndd = -2.0 * orbit.k2**2 * e * math.sin(nu) * rho**3
        k = mu / (p / rho) ** 3
        return [vx, vy, vz, ndd * z + 2 * nd * vz + nd**2 * x - k * x, -k * yy,
                -ndd * x - 2 * nd * vx + nd**2 * z + 2 * k * z, nd]
    return f


def check(vehicle: str, plan_path: str, config: str | None = None, los_step: float = 0.5,
          rw_step: float = 0.25) -> dict:
    """Largest violation of every NLP constraint on the dense grids (module docstring)."""
    sc = load_scenario(config, vehicle)
    p = sc.problem
    plan = plan_from_file(sc, plan_path).nlp.plan
    d = p.lvlh_impulses(plan.dv, p.basis["node"] @ plan.c)  # (N+1, 3) LVLH impulses (3.1)
    f = _th_rhs(p.orbit)
    y = np.r_[p.x0, p.nu0]
    los_margin, los_at_samples, pos = np.inf, np.inf, []
    h = p.dt / p.n_los
    for j in range(p.N):
        y[3:6] += d[j]
        t = j * p.dt + np.arange(0.0, p.dt + 1e-9, los_step)
        sol = solve_ivp(f, (t[0], t[-1]), y, t_eval=t, method="DOP853", rtol=1e-12,
                        atol=1e-12)
        mt = p.los.margins(sol.y[:3].T).min(axis=1)
        los_margin = min(los_margin, float(mt.min()))
        # the planner's own cone instants t_{j,l} (thesis (3.18)) among the dense times
        u = (t - j * p.dt) / h
        at = (np.abs(u - np.rint(u)) < 1e-9) & (u > 0.5)
        if at.any():
            los_at_samples = min(los_at_samples, float(mt[at].min()))
        pos.append(sol.y[:3].T)
        y = sol.y[:, -1].copy()
    y[3:6] += d[p.N]
    term = y[:6] - p.xf
    # wheels: (3.14) momentum and (3.13) torque of the spline, dense in time
    t = np.arange(0.0, p.duration + 1e-9, rw_step)
    s, sd, sdd = (p.spline.evaluate(plan.c, t, o) for o in range(3))
    w, wd = p.omega_li(t)
    J, h = p.vehicle.inertia, p.h_tot
    H = np.array([wheel_momentum_point(s[i], sd[i], w[i], J, h) for i in range(t.size)])
    Hd = np.array([wheel_torque_point(s[i], sd[i], sdd[i], w[i], wd[i], J, h)
                   for i in range(t.size)])
    wh = p.vehicle.wheels
    out = {
        "dv_total_m_s": float(plan.dv.sum()),
        "los_min_margin_m": float(los_margin),
        "los_min_margin_at_samples_m": float(los_at_samples),
        "terminal_position_error_m": float(np.linalg.norm(term[:3])),
        "terminal_velocity_error_m_s": float(np.linalg.norm(term[3:])),
        "thruster_bound_violation_m_s": float(max(-plan.dv.min(), (
            plan.dv - p.vehicle.thrusters.dv_max[:, None]).max(), 0.0)),
        "wheel_momentum_peak_over_limit": float(np.max(np.abs(H) / wh.h_max)),
        "wheel_torque_peak_over_limit": float(np.max(np.abs(Hd) / wh.hdot_max)),
        "sigma_end_error": float(np.abs(s[-1] - p.sigmaf).max()),
        "sigma_dot_end": float(np.abs(sd[-1]).max()),
        "thrusters_span_space": float(p.vehicle.thrusters.spans_space()),
        "wheel_time_within_1pct_of_a_limit": float(np.mean(
            (np.abs(H) / wh.h_max >= 0.99).any(axis=1)
            | (np.abs(Hd) / wh.hdot_max >= 0.99).any(axis=1))),
        "sigma_norm_max": float(np.linalg.norm(s, axis=1).max()),
    }
    return out


def main(argv: list[str] | None = None) -> dict:
    """Command line: check the plan file and print every figure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="cargo")
    ap.add_argument("--plan", required=True)
    ap.add_argument("--config", default=None)
    ap.add_argument("--los-step", type=float, default=0.5)
    ap.add_argument("--rw-step", type=float, default=0.25)
    a = ap.parse_args(argv)
    out = check(a.vehicle, a.plan, a.config, a.los_step, a.rw_step)
    for k, v in out.items():
        print(f"{k:34s} {v:.6g}")
    return out


if __name__ == "__main__":
    main()
