"""Why a closed-loop rendezvous run leaves the LOS cone: its exit against the back-off's bound.

What it shows: for each seed, one closed loop (the scenario's MPC, the given NLP plan) and, at
its deepest exit of the cone on the truth's dense samples, the impulse fired at the start of
that interval (node j): the realized execution error of that impulse against the bound the
QP's execution-error back-off assumed (``[mpc] los_backoff_sigmas``, thesis-free option,
docs/RESULTS.md seventh session), measured as the drift of the exiting row at the exit
instant, ``g' e`` with ``g = Phi_rv(t_e, t_j)' a`` (Yamanaka-Ankersen STM) and ``e`` the fired
LVLH impulse minus the commanded one; and the row's margin with the execution error removed
(what a perfect execution of the same command would have left). The realized draws are
replayed from the seed (the same generator calls as ``run_closed_loop``) and checked against
the impulse the truth recorded. Every realization's active-thruster level draws and
misalignment angles are also counted against the bounds.

    python examples/rendezvous_exit_diagnosis.py --vehicle cargo \
        --config examples/rendezvous_cargo_var_cone_safe.toml \
        --plan results/rendezvous-mc-cargo-var-cone-safe20/plan/plan_nlp.npz --seeds 80 \
        [--set 'mpc.refit_end_slope="clamped"']
"""

from __future__ import annotations

import argparse
import json
import math
import tomllib

import numpy as np

from proxops.astro.mrp import dcm_from_mrp
from proxops.astro.relative.yamanaka import ya_time_stm
from proxops.astro.thrusters import misalignment_dcm
from proxops.control.flatness.mpc import FlatnessMpc
from proxops.scenarios.rendezvous import load_scenario
from proxops.scenarios.rendezvous.mission import run_closed_loop
from proxops.scenarios.rendezvous.run import plan_from_file


def replay_draws(mishaps, seed: int, n_fires: int, n_thrusters: int):
    """The misalignments [rad] (n_fires, 3) and level errors (n_fires, n_T) that
    ``run_closed_loop`` draws for ``seed`` (same generator, same call order)."""
    rng = np.random.default_rng(seed)
    run = mishaps.draw_misalignment(rng)
    th, eps = [], []
    for _ in range(n_fires):
        th.append(run if mishaps.misalignment_draw == "per_run"
                  else mishaps.draw_misalignment(rng))
        eps.append(mishaps.draw_levels(rng, n_thrusters))
    return np.array(th), np.array(eps)


def backoff_bound(g: np.ndarray, U: np.ndarray, dv: np.ndarray, eps_max: float,
                  theta_max: float) -> float:
    """``sum_p c_p dV_p``: the QP's back-off of a row with ``g`` for the impulse ``dv`` along
    the LVLH directions ``U`` (3, n_T) (Rodrigues bound of ``FlatnessMpc._execution_backoff``,
    written out again here)."""
    gu = np.abs(g @ U)
    pg = np.sqrt(np.maximum(g @ g - gu**2, 0.0))
    d = math.sin(theta_max) * pg + (1.0 - math.cos(theta_max)) * (gu + 0.5 * pg)
    return float(np.sum((eps_max * gu + (1.0 + eps_max) * d) * dv))


def diagnose(vehicle: str, config: str | None, plan_path: str, seeds: list[int],
             overrides: dict | None = None) -> list[dict]:
    sc = load_scenario(config, vehicle, overrides)
    p = sc.problem
    plan = plan_from_file(sc, plan_path).nlp.plan
    mpc = FlatnessMpc(p, sc.mpc)
    W = p.vehicle.thrusters.directions
    eps_max, th_max = sc.mpc.los_backoff_level, math.radians(sc.mpc.los_backoff_misalignment_deg)
    out = []
    for seed in seeds:
        r = run_closed_loop(p, plan, mpc, sc.mishaps, seed, truth_rtol=sc.truth_rtol)
        nodes = r["nodes"]
        th, eps = replay_draws(sc.mishaps, seed, len(nodes), W.shape[0])
        # the replay against the impulses the truth fired (an independent reconstruction)
        replay_err = max(float(np.linalg.norm(
            dcm_from_mrp(n["sigma"]).T @ misalignment_dcm(th[i]) @ (W.T @ (n["dv"] * (1 + eps[i])))
            - n["dv_lvlh"])) for i, n in enumerate(nodes))
        active = np.array([n["dv"] > 1e-6 for n in nodes])
        rec = {"seed": seed, "dv_mpc_m_s": r["dv_mpc_m_s"], "qp_failures": r["qp_failures"],
               "qp_recoveries": r["qp_recoveries"], "replay_error_m_s": replay_err,
               "active_draws": int(active.sum()),
               "active_level_draws_beyond_bound": int((np.abs(eps) > eps_max)[active].sum()),
               "max_active_level_error": float(np.abs(eps)[active].max()),
               "misalignment_beyond_bound": int((np.degrees(np.linalg.norm(th, axis=1))
                                                 > math.degrees(th_max)).sum()),
               "exits": r["los_violations"], "deepest_m": r["los_max_depth_m"]}
        t = np.array([s[0] for s in r["samples"]])
        marg = p.los.margins(np.array([s[1][:3] for s in r["samples"]]))  # (S, 5)
        if r["los_violations"]:
            s_i, row = np.unravel_index(np.argmin(marg), marg.shape)
            t_e = float(t[s_i])
            j = math.ceil(t_e / p.dt - 1e-9) - 1  # samples lie in (t_j, t_{j+1}]
            n = nodes[j]
            R_t = dcm_from_mrp(n["sigma"]).T
            U = R_t @ W.T  # commanded LVLH directions at the measured attitude
            e = n["dv_lvlh"] - U @ n["dv"]  # the execution error of node j's impulse
            phi = ya_time_stm(t_e, j * p.dt, float(p.nu_at(j * p.dt)), p.orbit)
            g = phi[:3, 3:6].T @ p.los.A[row, :3]
            act = n["dv"] > 1e-6
            rec.update({
                "exit_time_s": t_e, "exit_plane": int(row), "exit_depth_m": float(-marg[s_i, row]),
                "interval_node": j, "impulse_at_node_m_s": float(n["dv"].sum()),
                "realized_row_drift_m": float(g @ e),
                "backoff_bound_m": backoff_bound(g, U, n["dv"], eps_max, th_max),
                "margin_with_perfect_execution_m": float(marg[s_i, row] + g @ e),
                "level_errors_active": eps[j][act].round(4).tolist(),
                "misalignment_deg": float(np.degrees(np.linalg.norm(th[j]))),
                "qp_status_at_node": r["qp_status"][j - 1] if j >= 1 else "NLP plan",
            })
        out.append(rec)
        print(json.dumps(rec), flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--vehicle", default="cargo")
    ap.add_argument("--config", default=None)
    ap.add_argument("--plan", required=True)
    ap.add_argument("--seeds", type=int, nargs="+", required=True)
    ap.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE",
                    help="override on top of the config (VALUE in TOML), as proxops sweep")
    a = ap.parse_args()
    over: dict = {}
    for item in a.set:
        key, _, value = item.partition("=")
        table, _, name = key.partition(".")
        over.setdefault(table, {})[name] = tomllib.loads(f"v = {value}")["v"]
    diagnose(a.vehicle, a.config, a.plan, a.seeds, over)


if __name__ == "__main__":
    main()
