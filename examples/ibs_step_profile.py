"""CPU time of one IBS control step, split into its parts (issue 10, performance).

What it shows: the ``zenit2`` mission (the default: Kalman navigation, estimated target
attitude, detumbling loop) is built and stepped ``WARMUP`` steps, then ``STEPS`` more steps
with ``time.process_time`` around the step and around each of its parts, by wrapping them
on the mission object: the truth's interval (``truth``), the MPC step (``mpc``), the
navigation and sensing kernels (``sense_navigate``), the W mismatch (``mismatch``), the
attitude update (``attitude_update``: sample, EKF update, beam model at the estimates), the
EKF prediction (``attitude_predict``), the detumbling reference and its hand-over to the
MPC (``reference``), the recorder (``recorder``); ``rest`` is the step's time outside them
(the Python of :meth:`IbsMission.step` itself). Each wrapper adds two clock reads (~0.3 us
in all, charged to ``rest``). Prints one JSON object with microseconds per step.

Run: ``python examples/ibs_step_profile.py [STEPS [WARMUP]]`` (default 1440 steps, i.e. two
days, after 20 warm-up steps; ~1-2 min of CPU with the synthesis).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from typing import Any

import proxops.scenarios.ibs_deorbit.mission as mission_module
from proxops.estimation.attitude import RigidBodyAttitudeFilter
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission

_clock = time.process_time


def _timed(fn: Callable, key: str, acc: dict[str, float]) -> Callable:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = _clock()
        try:
            return fn(*args, **kwargs)
        finally:
            acc[key] += _clock() - t0
    return wrapper


def profile(steps: int = 1440, warmup: int = 20) -> dict[str, Any]:
    """Step a fresh ``zenit2`` mission and return the per-part CPU per step [us]."""
    t0 = _clock()
    mission = IbsMission(load_scenario(preset="zenit2"))
    synthesis_s = _clock() - t0
    for _ in range(warmup):
        mission.step()
    acc = dict.fromkeys(("truth", "mpc", "sense_navigate", "mismatch", "attitude_update",
                         "attitude_predict", "reference", "recorder"), 0.0)
    m = mission
    m.truth.propagate_interval = _timed(m.truth.propagate_interval, "truth", acc)
    m.tuning.mpc.step = _timed(m.tuning.mpc.step, "mpc", acc)
    for name in ("sense", "navigate"):
        setattr(mission_module, name, _timed(getattr(mission_module, name), "sense_navigate",
                                             acc))
    m._book_mismatch = _timed(m._book_mismatch, "mismatch", acc)
    m._attitude_update = _timed(m._attitude_update, "attitude_update", acc)
    advance = RigidBodyAttitudeFilter.advance
    RigidBodyAttitudeFilter.advance = _timed(advance, "attitude_predict", acc)
    m.detumble_reference = _timed(m.detumble_reference, "reference", acc)
    m.tuning.mpc.set_reference = _timed(m.tuning.mpc.set_reference, "reference", acc)
    m.recorder.append = _timed(m.recorder.append, "recorder", acc)  # the first row
    m.recorder.append_unchecked = _timed(m.recorder.append_unchecked, "recorder", acc)
    total = 0.0
    index0, rhs0 = m.tuning.index, m.truth.n_rhs
    try:
        for _ in range(steps):
            t0 = _clock()
            m.step()
            total += _clock() - t0
            if m.tuning.index != index0 or m.done():
                raise RuntimeError("re-tuned or ended inside the window: start earlier")
    finally:
        RigidBodyAttitudeFilter.advance = advance
    per = {k: 1e6 * v / steps for k, v in acc.items()}
    per["rest"] = 1e6 * total / steps - sum(per.values())
    return {"steps": steps, "warmup": warmup, "synthesis_cpu_s": synthesis_s,
            "step_cpu_us": 1e6 * total / steps, "parts_cpu_us": per,
            "truth_rhs_per_step": (m.truth.n_rhs - rhs0) / steps}


def main(argv: list[str]) -> dict[str, Any]:
    steps = int(argv[0]) if argv else 1440
    warmup = int(argv[1]) if len(argv) > 1 else 20
    out = profile(steps, warmup)
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
