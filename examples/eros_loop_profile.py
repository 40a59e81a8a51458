"""Where the CPU time of the Eros closed loop goes (issue 14 §4: the 14-day run's budget).

What it shows: the CPU milliseconds per 360-s orbit-MPC period of each part of the closed
loop (truth, both UKFs, sensors, guidance, both MPCs) and their shares of the total.

Builds the loop of ``proxops run eros --navigation ukf`` (both UKFs, both MPCs, one
satellite), runs one orbit-MPC period to load the JIT caches, then ``--days`` of periods with
the CPU time (``time.process_time``) of each part accumulated: truth propagation, attitude
UKF, orbit UKF, the sensors, the navigation adapter as a whole, the attitude and orbit
guidance and MPCs. Prints CPU ms per orbit-MPC period (360 s) and the share of the total.

The parts are wrapped, not sampled, so the table adds up (the remainder is the scheduler and
logging). CPU time on a loaded machine is inflated by the other processes (shared caches and
cores): compare two codes back to back at the same load. To profile another checkout (e.g.
the code before a change) put its ``src`` first on the path:

    python examples/eros_loop_profile.py [--days 0.1] [--inclination 90]
        [--controller learning|keplerian]
    git archive <commit> src | tar -x -C /tmp/base
    PYTHONPATH=/tmp/base/src python examples/eros_loop_profile.py --days 0.1
"""

from __future__ import annotations

import argparse
import collections
import time


def profile(days: float = 0.1, inclination: float = 90.0, controller: str = "learning"
            ) -> dict[str, float]:
    """CPU seconds per orbit-MPC period of each part, and ``total``."""
    from proxops.scenarios.eros.mission import build_loop
    from proxops.scenarios.eros.mission_config import ErosRunConfig

    cfg = ErosRunConfig(days=max(days, 1e-3), navigation="ukf", controller=controller,
                        inclination_deg=inclination)
    loop, y = build_loop(cfg)
    acc: collections.Counter = collections.Counter()

    def wrap(obj, name: str, key: str) -> None:
        if not hasattr(obj, name):  # an older checkout without this part
            return
        f = getattr(obj, name)

        def timed(*a, **k):
            c = time.process_time()
            out = f(*a, **k)
            acc[key] += time.process_time() - c
            return out
        setattr(obj, name, timed)

    nav = loop.nav
    for obj, name, key in ((loop.truth, "step", "truth"), (nav.att, "step", "attitude UKF"),
                           (nav.orb, "step", "orbit UKF"), (nav.lms, "measure", "landmarks"),
                           (nav.star, "measure", "star tracker"), (nav.gyro, "measure", "gyro"),
                           (nav, "update", "navigation (all)"),
                           (loop.am, "step", "attitude MPC (per step)"),
                           (loop.am, "prepare", "attitude MPC model (per period)"),
                           (loop.am, "step_in", "attitude MPC (shared model)"),
                           (loop.ag, "reference", "attitude guidance"),
                           (loop.om.mpc, "step", "orbit MPC"),
                           (loop.og, "reference", "orbit guidance"),
                           (loop, "_record", "logging")):
        wrap(obj, name, key)
    period = loop.om.mpc.dt
    y = loop.orbit_period(0.0, y)  # JIT caches, solver set-up
    acc.clear()
    n = max(1, round(days * 86400.0 / period))
    t = period
    c0 = time.process_time()
    for _ in range(n):
        y = loop.orbit_period(t, y)
        t += period
    out = {k: v / n for k, v in acc.items()}
    out["total"] = (time.process_time() - c0) / n
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=float, default=0.1)
    ap.add_argument("--inclination", type=float, default=90.0)
    ap.add_argument("--controller", choices=("learning", "keplerian"), default="learning")
    a = ap.parse_args()
    res = profile(a.days, a.inclination, a.controller)
    tot = res.pop("total")
    print(f"total {1e3 * tot:.1f} ms CPU per orbit-MPC period = {tot * 86400 / 360:.1f} s "
          "per simulated day (loop only)")
    for k, v in sorted(res.items(), key=lambda kv: -kv[1]):
        print(f"  {k:32s} {1e3 * v:7.1f} ms  {100 * v / tot:5.1f} %")


if __name__ == "__main__":
    main()
