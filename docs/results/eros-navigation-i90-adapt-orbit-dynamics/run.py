"""14 days, current defaults plus FilterTuning(adapt_orbit='dynamics')."""
from proxops.cli.common import check_output_dir
from proxops.estimation.eros_filters import FilterTuning
from proxops.scenarios.eros import NavigationConfig, run_eros_navigation
from proxops.sim.results import claim_output_dir

out = check_output_dir("results/nav-i90-orbdyn")
claim_output_dir(out, overwrite=False)
cfg = NavigationConfig(days=14, tuning=FilterTuning(adapt_orbit="dynamics"))
folder, summary = run_eros_navigation(cfg, out, quiet=False)
for k in ("position_error_mean_m", "position_error_max_m", "radial_error_mean_m",
          "attitude_error_max_deg", "gyro_bias_error_deg_h"):
    print(k, summary[k])
print(summary["gravity_error_pct"])
