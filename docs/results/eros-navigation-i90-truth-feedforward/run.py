"""Targeted run (focus 3): the navigation-only scenario with the orbit's feed-forward (6.29)
computed on the TRUE 15x15 field (the filters unchanged: they still estimate the field and
the attitude filter still borrows the orbit filter's degree 3-4). Only the orbit flown
changes (it no longer drifts down through the unmodelled degrees 5-15)."""
import sys

from proxops.astro.smallbody import ErosModel
from proxops.scenarios.eros import NavigationConfig, run_eros_navigation
from proxops.scenarios.eros import navigation as nav
from proxops.sim.results import claim_output_dir

g = ErosModel().gravity
orig = nav.gravity_feedforward
def ff_truth(mee, t, C, S, mu, radius, omega, phase, limit):
    return orig(mee, t, g.C, g.S, mu, radius, omega, phase, limit)
nav.gravity_feedforward = ff_truth
out = sys.argv[1]  # e.g. results/nav-i90-truthff; run from the repository root
days = float(sys.argv[2]) if len(sys.argv) > 2 else 14.0
claim_output_dir(out, overwrite=False)
folder, s = run_eros_navigation(NavigationConfig(days=days), out, quiet=True)
print({k: s[k] for k in ("position_error_mean_m", "gyro_bias_error_deg_h", "radius_min_m",
                         "radius_max_m")})
