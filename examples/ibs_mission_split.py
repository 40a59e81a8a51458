"""CPU time of a whole IBS mission, split into its syntheses (by stage) and its steps (by part).

What it shows: ``proxops run ibs-deorbit --preset zenit2`` (or a preset / days of your
choice) is run in this process with ``time.process_time`` around each part, by wrapping
functions at module / class level (so the wrappers follow every re-tuning): the imports,
each synthesis (``tune``) split into W (``disturbance_set``), the K_c design (its SDP solves
and its exact scores), the tightening, Omega_a (Gilbert-Tan), the condensed QP with its
redundancy removal, and the certificate (its Chebyshev and invariance LPs); the control
steps outside the re-tunings, split like ``examples/ibs_step_profile.py`` (truth, MPC step,
sensing and navigation kernels, W mismatch, attitude update and prediction, reference,
recorder, the rest of ``IbsMission.step``); the checkpoints; the outputs (time series,
figures, report, certificate). Each wrapper adds two clock reads (~0.3 us), charged to its
caller. Prints one JSON object (seconds) and writes it to ``OUT/split.json``.

Run: ``python examples/ibs_mission_split.py OUT [PRESET [DAYS]]`` (default ``zenit2``, the
whole mission: ~1 min of CPU).
"""

from __future__ import annotations

import time

_T_START = time.process_time()

import json  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import proxops.scenarios.ibs_deorbit.mission as mission_module  # noqa: E402
from proxops.control import lmi_gain, mpc_tracking  # noqa: E402
from proxops.estimation.attitude import RigidBodyAttitudeFilter  # noqa: E402
from proxops.scenarios.ibs_deorbit import certificate, controller, run  # noqa: E402
from proxops.scenarios.ibs_deorbit.config import load_scenario  # noqa: E402
from proxops.sets import polytope  # noqa: E402
from proxops.sim.recorder import Recorder  # noqa: E402
from proxops.sim.truth.ibs import IbsTruth  # noqa: E402

_clock = time.process_time
_IMPORTS_S = _clock() - _T_START


def _wrap(owner: Any, name: str, key: str, acc: dict[str, float],
          calls: dict[str, int], each: dict[str, list[float]]) -> None:
    fn = getattr(owner, name)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = _clock()
        try:
            return fn(*args, **kwargs)
        finally:
            dt = _clock() - t0
            acc[key] = acc.get(key, 0.0) + dt
            calls[key] = calls.get(key, 0) + 1
            if key in each:
                each[key].append(dt)
    setattr(owner, name, wrapper)


#: (owner, attribute, key): the synthesis stages, then the step's parts, then the rest
_SYNTHESIS = [
    (controller, "tune", "synthesis"),
    (controller, "disturbance_set", "synthesis: W (disturbance_set)"),
    (mpc_tracking, "lmi_tightening_gain", "synthesis: K_c design"),
    (lmi_gain, "tightening_score", "synthesis: K_c design: exact scores"),
    (mpc_tracking, "tightened_sets", "synthesis: tightening (+ emptiness LPs)"),
    (mpc_tracking, "max_positive_invariant", "synthesis: Omega_a (Gilbert-Tan)"),
    (mpc_tracking, "condense", "synthesis: condensed QP"),
    (polytope, "_drop_redundant_rows", "synthesis: [every redundancy-removal loop]"),
    (certificate, "build_certificate", "certificate"),
    (certificate, "_chebyshev", "certificate: Chebyshev LPs"),
    (certificate, "_invariance_violation", "certificate: invariance LPs"),
]
_STEP = [
    (IbsTruth, "propagate_interval", "step: truth"),
    (mpc_tracking.RobustMpcTracking, "step", "step: MPC step"),
    (mission_module, "sense", "step: sensing and navigation kernels"),
    (mission_module, "navigate", "step: sensing and navigation kernels"),
    (mission_module.IbsMission, "_book_mismatch", "step: W mismatch"),
    (mission_module.IbsMission, "_attitude_update", "step: attitude update"),
    (RigidBodyAttitudeFilter, "advance", "step: attitude prediction"),
    (mission_module.IbsMission, "detumble_reference", "step: reference"),
    (mpc_tracking.RobustMpcTracking, "set_reference", "step: reference"),
    (Recorder, "append", "step: recorder"),
    (Recorder, "append_unchecked", "step: recorder"),
    (mission_module.IbsMission, "step", "steps (all)"),
    (mission_module.IbsMission, "save", "checkpoints"),
    (run, "_write_outputs", "outputs"),
]


def _sdp_solves(acc: dict[str, float], calls: dict[str, int]) -> None:
    """Time the K_c SDP solves inside the design (the family's returned ``solve``)."""
    family = lmi_gain._sdp_family

    def wrapped(*args: Any, **kwargs: Any) -> Callable:
        solve = family(*args, **kwargs)

        def timed(lam: float) -> Any:
            t0 = _clock()
            try:
                return solve(lam)
            finally:
                acc["synthesis: K_c design: SDP solves"] = (
                    acc.get("synthesis: K_c design: SDP solves", 0.0) + _clock() - t0)
                calls["synthesis: K_c design: SDP solves"] = (
                    calls.get("synthesis: K_c design: SDP solves", 0) + 1)
        return timed
    lmi_gain._sdp_family = wrapped


def split(out: str, preset: str = "zenit2", days: float | None = None) -> dict[str, Any]:
    """Run the mission into ``out`` and return the CPU split [s] (module doc)."""
    acc: dict[str, float] = {}
    calls: dict[str, int] = {}
    each: dict[str, list[float]] = {"synthesis": [], "certificate": []}
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in _SYNTHESIS + _STEP]
    saved += [(mission_module, "tune", mission_module.tune),
              (lmi_gain, "_sdp_family", lmi_gain._sdp_family)]
    try:
        for owner, name, key in _SYNTHESIS + _STEP:
            _wrap(owner, name, key, acc, calls, each)
        # the mission module imported `tune` by name: point it at the wrapped one
        mission_module.tune = controller.tune
        _sdp_solves(acc, calls)
        scenario = load_scenario(preset=preset)
        if days is not None:
            scenario = scenario.replace_simulation(max_days=float(days))
        t0 = _clock()
        _, summary = run.run_mission(scenario, out, quiet=True, overwrite=True)
        total = _clock() - t0
    finally:  # the wrapped functions restored (in reverse: a name wrapped twice comes back)
        for owner, name, fn in reversed(saved):
            setattr(owner, name, fn)
    steps = acc["steps (all)"] - acc.get("synthesis", 0.0) - acc.get("certificate", 0.0)
    parts = {k: v for k, v in acc.items() if k.startswith("step: ")}
    parts["step: rest of IbsMission.step"] = steps - sum(parts.values())
    res = {
        "preset": preset, "days": summary["simulated_days"],
        "control_instants": summary["control_instants"],
        "cpu_imports_s": _IMPORTS_S, "cpu_run_mission_s": total,
        "cpu_total_s": _clock() - _T_START,
        "syntheses": calls.get("synthesis", 0), "synthesis_cpu_each_s": each["synthesis"],
        "certificate_cpu_each_s": each["certificate"],
        "cpu_steps_without_retunes_s": steps,
        "cpu_step_us": 1e6 * steps / max(summary["control_instants"], 1),
        "cpu_s": {k: v for k, v in sorted(acc.items()) if not k.startswith("step: ")},
        "step_parts_cpu_s": parts, "calls": calls,
        # set-up outside the steps but for the first tuning (scenario, truth, filters)
        "cpu_setup_other_s": total - acc["steps (all)"] - acc.get("outputs", 0.0)
        - acc.get("checkpoints", 0.0) - each["synthesis"][0] - each["certificate"][0],
    }
    Path(out, "split.json").write_text(json.dumps(res, indent=1))
    return res


def main(argv: list[str]) -> dict[str, Any]:
    if not argv:
        raise SystemExit("usage: python examples/ibs_mission_split.py OUT [PRESET [DAYS]]")
    out = split(argv[0], argv[1] if len(argv) > 1 else "zenit2",
                float(argv[2]) if len(argv) > 2 else None)
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
