"""Continuous-thrust NRHO rendezvous: where the robust controller's effort goes, and how the
robust / non-robust effort ratio (thesis Sec. 4.5.3: ~0.32) moves with the [AMB] choices of
notes ch. 4 Sec. 9.7.

    python examples/nrho_effort_sensitivity.py --seeds 5
    python examples/nrho_effort_sensitivity.py --diagnose 1000

What it shows: the first form runs both controllers on seeds 1000.. for each variant (a
scenario override) and prints a Markdown table (the effort ratio of the commanded ``u``, the
thesis's definition, and two other readings of "control effort": the same integral of the
applied ``u*`` with the mishaps, and ``int |u|_1 dt``); the second prints, for the robust run of one
seed, the LOS tightening of the ``x >= 0`` row (the deepest row) at three places of each step's
horizon: the first sample ``t_{k+1}``, the manoeuvre's end ``t_N`` and the horizon's end
``t_{k+N}`` (the deepest of the five rows; in brackets the ``x >= 0`` row alone).
"""

from __future__ import annotations

import argparse

import numpy as np

from proxops.scenarios.nrho import load_scenario, mission

VARIANTS: dict[str, dict] = {
    "preset (gamma_zeta = 1 per (um/s^2)^2)": {},
    "gamma_zeta = 0.01": {"controller": {"gamma_zeta": 0.01}},
    "gamma_zeta = 100": {"controller": {"gamma_zeta": 100.0}},
    "gamma_zeta = 1e4": {"controller": {"gamma_zeta": 1e4}},
    "tightening = gaussian": {"controller": {"tightening": "gaussian"}},
    "covariance_form = exact": {"controller": {"covariance_form": "exact"}},
    "rho_f = [2, 0, 0] m": {"controller": {"rho_f_m": [2.0, 0.0, 0.0]}},
    "infeasible_action = zero": {"controller": {"infeasible_action": "zero"}},
    "bias x10 (1.7 um/s^2 half-width)": {"mishaps": {"additive_bias_halfwidth_m_s": 1.7e-6}},
    "mishaps drawn per run": {"mishaps": {"per_impulse": False}},
    "tightening_end = t_f (no tightening after t_N)": {"controller": {"tightening_end": "t_f"}},
    "horizon_end = t_f (horizon shrinking to t_N)": {"controller": {"horizon_end": "t_f"}},
    "LVLH j_L = +h (the prose's axes)": {"orbit": {"lvlh_j_axis": "momentum"}},
}


def _row(name: str, overrides: dict, seeds: range) -> str:
    sc = load_scenario(None, "continuous", overrides)
    out = {}
    for ctl in ("robust", "nominal"):
        eff, los, err, inf, last, app, l1 = [], [], [], [], [], [], []
        for s in seeds:
            r = mission.simulate(sc, ctl, s)
            e = np.sum(r.u**2, axis=1)
            t = r.t[1:]
            eff.append(r.metrics["control_effort_um2_s4"])
            app.append(r.metrics["control_effort_applied_um2_s4"])
            l1.append(r.metrics["control_l1_m_s"])
            los.append(r.metrics["los_satisfied"])
            err.append(r.metrics["terminal_position_error_m"])
            inf.append(r.metrics["qp_infeasible"] > 0)
            last.append(e[t > t[-1] - 3600.0].sum() / max(e.sum(), 1e-300))
        out[ctl] = (np.mean(eff), 100 * np.mean(los), np.median(err), int(np.sum(inf)),
                    100 * np.mean(last), np.mean(app), np.mean(l1))
    r_, n_ = out["robust"], out["nominal"]
    return (f"| {name} | {r_[0]:.0f} | {n_[0]:.0f} | {r_[0] / n_[0]:.2f} | "
            f"{r_[5] / n_[5]:.2f} | {r_[6] / n_[6]:.2f} | {r_[1]:.0f} / "
            f"{n_[1]:.0f} | {r_[2]:.1f} / {n_[2]:.1f} | {r_[3]} / {n_[3]} | {r_[4]:.0f} / "
            f"{n_[4]:.0f} |")


def _diagnose(seed: int) -> None:
    sc = load_scenario(None, "continuous")
    mpc = mission.model(sc).mpc
    N, nl = sc.controller.n_intervals, sc.controller.n_los
    orig = mpc.plan

    def plan(k, x, mean=None, cov=None, u_state=None):
        p = orig(k, x, mean, cov, u_state)
        if cov is not None and np.any(cov):
            b = mpc.step_data(k).compact.tightening(np.asarray(cov), mpc.alpha,
                                                    mpc.settings.tightening, mpc.settings.p)
        else:
            b = np.zeros((mpc.n_samples, 5))
        worst = -b[nl - 1::nl].min(axis=1)  # deepest row at the nodes t_{k+1} .. t_{k+N}
        keep_out = -b[nl - 1::nl, 4]  # the x >= 0 row
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0)) if cov is not None else np.zeros(6)
        print(f"| {k} | {x[0]:.1f} | {worst[0]:.2f} | {worst[N - k - 1]:.1f} "
              f"({keep_out[N - k - 1]:.1f}) | {worst[-1]:.0f} | {np.linalg.norm(sd[:3]):.3f} | "
              f"{1e3 * np.linalg.norm(sd[3:]):.3f} | {p.status} |")
        return p

    mpc.plan = plan
    print("| k | x [m] | tightening at t_{k+1} [m] | at t_N (x >= 0 row) [m] | "
          "at t_{k+N} [m] | "
          "|sigma_pos| [m] | |sigma_vel| [mm/s] | QP |")
    print("|---|---|---|---|---|---|---|---|")
    try:
        r = mission.simulate(sc, "robust", seed)
    finally:
        mpc.plan = orig
    print(f"\neffort {r.metrics['control_effort_um2_s4']:.0f} (um/s^2)^2, final error "
          f"{r.metrics['terminal_position_error_m']:.2f} m, LOS satisfied "
          f"{r.metrics['los_satisfied']}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 1000 .. 1000 + n - 1")
    ap.add_argument("--diagnose", type=int, default=None, help="per-step tightening of a seed")
    a = ap.parse_args()
    if a.diagnose is not None:
        _diagnose(a.diagnose)
        return
    if a.seeds < 1:
        raise SystemExit(f"--seeds = {a.seeds}: must be >= 1")
    print("| variant | robust effort | non-robust effort | ratio | ratio, applied u* | "
          "ratio, int |u|_1 dt | LOS % (R / NR) | "
          "median final error m (R / NR) | runs with an infeasible QP (R / NR) | "
          "effort in the last hour % (R / NR) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, ov in VARIANTS.items():
        print(_row(name, ov, range(1000, 1000 + a.seeds)), flush=True)


if __name__ == "__main__":
    main()
