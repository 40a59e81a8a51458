"""Tuning of the IBS robust MPC for tracking: one controller per (mean motion, chaser mass).

The paper re-tunes at mean altitudes 740, 640, 540 and 440 km "with the current mass and mean
motion" (Sec. 4.5.3). A tuning builds X and U (eqs. 39-46, U with the current mass), the
disturbance set W of Sec. 4.4 at that altitude, the gains (K_t, P by LQR; K_c by LMI) and the
sets of the MPC for tracking, and the condensed QP (:mod:`proxops.control.mpc_tracking`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from proxops.control.mpc_tracking import RobustMpcTracking, synthesize_tracking
from proxops.scenarios.ibs_deorbit.design import IBSDesign, build_design
from proxops.scenarios.ibs_deorbit.disturbances import DisturbanceSet, disturbance_set
from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters
from proxops.validation import InputError

__all__ = ["Tuning", "tune"]


@dataclass
class Tuning:
    """One synthesized controller and what it was built from."""

    index: int
    altitude_km: float
    m_c: float
    design: IBSDesign
    disturbances: DisturbanceSet
    mpc: RobustMpcTracking
    no_fire_s: float
    synthesis_s: float

    @property
    def u_max_cg(self) -> float:
        """Cold-gas acceleration bound of the tuning, F_CG / m_C [m/s^2] (eq. 43)."""
        return self.design.params.f_cg / self.m_c


def tune(params: IBSDeorbitParameters, altitude_km: float, m_c: float, *, index: int = 0,
         backend: str = "daqp") -> Tuning:
    """Synthesize the controller for mean altitude ``altitude_km`` and chaser mass ``m_c``.

    The no-fire threshold of the cold-gas thrusters is the pulse width of the largest command
    that may be skipped without leaving the filter-mismatch bound (eq. 56), or the paper's
    0.15 s (``no_fire_threshold = "paper"``, then covered by the filter source of W), and never
    below the thrusters' minimum pulse ``cg_min_on_time``.
    """
    t0 = time.perf_counter()
    design = build_design(params, altitude_km=altitude_km, m_c=m_c)
    dset = disturbance_set(design=design)
    p = params
    try:
        tracking = synthesize_tracking(design.model.A, design.model.B, design.X, design.U,
                                       dset.W, p.horizon, np.diag(p.q_diag), np.diag(p.r_diag),
                                       np.diag(p.t_diag), lambda_t=p.lambda_t)
    except InputError as exc:  # name the tuning the user chose, not the internal matrices
        raise InputError("tuning (altitude_km, m_c)", (float(altitude_km), float(m_c)),
                         f"no robust MPC for tracking exists for this altitude and chaser "
                         f"mass ({exc.field}: {exc.rule})") from None
    mpc = RobustMpcTracking.from_design(tracking, backend=backend)
    no_fire = float(dset.no_fire_s)  # derived (eq. 56) or the paper's, >= cg_min_on_time
    return Tuning(index, float(altitude_km), float(m_c), design, dset, mpc, no_fire,
                  time.perf_counter() - t0)
