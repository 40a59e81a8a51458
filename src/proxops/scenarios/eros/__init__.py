"""Asteroid 433 Eros (thesis ch. 6): navigation (truth, sensors, the two adaptive UKFs).

The guidance and MPC of the chapter build on these objects (issue #14) in this package."""

from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.navigation import NavigationRun, simulate_navigation
from proxops.scenarios.eros.results import (
    REQUIRED_SUMMARY_KEYS,
    navigation_metrics,
    run_eros_navigation,
    write_navigation_results,
)

__all__ = [
    "REQUIRED_SUMMARY_KEYS",
    "NavigationConfig",
    "NavigationRun",
    "navigation_metrics",
    "run_eros_navigation",
    "simulate_navigation",
    "write_navigation_results",
]
