"""NRHO rendezvous with chance-constrained robust MPC (thesis ch. 4).

Setup (thesis Sec. 4.5, notes 9): a passive target on the Earth-Moon L2 southern 4:1 NRHO
(Table 4.1) starting at perilune; the chaser approaches along +x of the RTBP LVLH frame inside
a 30 deg LOS cone to the final point in 6 h (N = 40, 9 min sampling) with 41 impulses (preset
``impulsive``). The robust controller tightens the LOS rows with the on-line disturbance
estimate; the nominal (non-robust) controller is the same program without. Figures: the
trajectories (Figs. 4.5-4.6 / 4.9), the impulses (Fig. 4.7), the disturbance estimate
(Fig. 4.8), the Monte Carlo summary (Fig. 4.10) and the location study (Figs. 4.3-4.4).
"""

from proxops.scenarios.nrho.config import PRESETS, NrhoScenario, load_scenario
from proxops.scenarios.nrho.mission import model, simulate

__all__ = ["PRESETS", "NrhoScenario", "load_scenario", "model", "simulate"]
