"""Scenario file of the IBS deorbit mission: a validated model loadable from TOML.

A scenario file has two tables::

    [parameters]        # any field of IBSDeorbitParameters (paper Tables 1, 6, 7, Sec. 4)
    m_t = 9000.0
    retune_altitudes_km = [740.0, 640.0, 540.0, 440.0]

    [simulation]        # run control (SimulationSettings)
    max_days = 200.0
    seed = 1

Every value is checked before anything runs; a bad one raises
:class:`~proxops.validation.InputError` naming the field (``parameters.m_t``), the value and
the rule. Presets live in ``presets/*.toml`` next to this module: ``zenit2`` (the paper's
mission, run to 340 km) and ``quick`` (the same mission for a few orbits).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters
from proxops.scenarios.scenario_file import build_table, layered_config
from proxops.validation import InputError, require_choice, require_positive

__all__ = ["PRESETS", "IbsScenario", "SimulationSettings", "load_scenario"]

PRESET_DIR = Path(__file__).with_name("presets")
PRESETS = tuple(sorted(p.stem for p in PRESET_DIR.glob("*.toml")))
BEAM_GRIDS = ("accurate-alpha", "paper")
QP_BACKENDS = ("daqp", "osqp", "clarabel")


@dataclass(frozen=True)
class SimulationSettings:
    """Run control of the closed-loop mission.

    max_days: simulated time limit [days] (the mission also ends at the end altitude);
    seed: random seed (sensor noise and beam noise); beam_grid: "accurate-alpha" (closed-form
    alpha panels, exact at full impact) or "paper" (the paper's linear alpha rule);
    truth_rtol: relative tolerance of the truth integrator; qp_backend: daqp | osqp | clarabel;
    checkpoint_days: simulated days between checkpoints (0: none; a run also checkpoints when
    it is interrupted or fails). Checkpoints are placed in simulated time, not wall time, so
    that a resumed run repeats the uninterrupted one exactly;
    record_every: record one control instant in ``record_every``.
    """

    max_days: float = 200.0
    seed: int = 1
    beam_grid: str = "accurate-alpha"
    truth_rtol: float = 1e-10
    qp_backend: str = "daqp"
    checkpoint_days: float = 5.0
    record_every: int = 1

    def __post_init__(self) -> None:
        require_positive("simulation.max_days", self.max_days)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InputError("simulation.seed", self.seed, "must be an integer >= 0")
        require_choice("simulation.beam_grid", self.beam_grid, BEAM_GRIDS)
        rtol = require_positive("simulation.truth_rtol", self.truth_rtol)
        if rtol > 1e-6:
            raise InputError("simulation.truth_rtol", rtol, "must be <= 1e-6")
        require_choice("simulation.qp_backend", self.qp_backend, QP_BACKENDS)
        v = self.checkpoint_days
        if not isinstance(v, (int, float)) or isinstance(v, bool) or v < 0:
            raise InputError("simulation.checkpoint_days", v, "must be a number >= 0")
        r = self.record_every
        if isinstance(r, bool) or not isinstance(r, int) or r < 1:
            raise InputError("simulation.record_every", r, "must be an integer >= 1")


@dataclass(frozen=True)
class IbsScenario:
    """A resolved IBS deorbit scenario: physical parameters and run control."""

    parameters: IBSDeorbitParameters
    simulation: SimulationSettings
    name: str = "custom"

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario as plain data (what ``config.toml`` of a run holds)."""
        params = {k: (list(v) if isinstance(v, tuple) else v)
                  for k, v in asdict(self.parameters).items()}
        return {"name": self.name, "parameters": params, "simulation": asdict(self.simulation)}

    def replace_simulation(self, **changes: Any) -> IbsScenario:
        data = asdict(self.simulation)
        data.update(changes)
        return IbsScenario(self.parameters, _settings(data), self.name)


# one parameter per physical quantity (issue 9): a removed name says where its quantity is
_REMOVED = {
    "m_c_initial": "the chaser's initial mass is parameters.m_c0",
    "perigee_alt_km": "it was never read; the initial orbit is parameters.r_t0_eci and "
                      "v_t0_eci (paper Table 7); remove the line",
    "apogee_alt_km": "it was never read; the initial orbit is parameters.r_t0_eci and "
                     "v_t0_eci (paper Table 7); remove the line",
}


def _parameters(table: dict[str, Any]) -> IBSDeorbitParameters:
    for old, where in _REMOVED.items():
        if old in table:
            raise InputError(f"parameters.{old}", table[old],
                             f"is no longer a parameter: {where}")
    return build_table(IBSDeorbitParameters, table, "parameters")


def _settings(table: dict[str, Any]) -> SimulationSettings:
    return build_table(SimulationSettings, table, "simulation")


def scenario_from_dict(data: dict[str, Any], name: str = "custom") -> IbsScenario:
    """Build and validate a scenario from plain data (tables ``parameters``, ``simulation``)."""
    unknown = sorted(set(data) - {"parameters", "simulation", "name"})
    if unknown:
        raise InputError(unknown[0], data[unknown[0]],
                         "is not a table of an IBS scenario file (parameters, simulation)")
    for key in ("parameters", "simulation"):
        if not isinstance(data.get(key, {}), dict):
            raise InputError(key, data[key], "must be a table")
    return IbsScenario(_parameters(dict(data.get("parameters", {}))),
                       _settings(dict(data.get("simulation", {}))),
                       str(data.get("name", name)))


def load_scenario(config: str | Path | None = None, preset: str | None = None,
                  overrides: dict[str, Any] | None = None) -> IbsScenario:
    """Resolve a scenario: a preset (default ``zenit2``), then a TOML file, then overrides."""
    name = preset or "zenit2"
    return scenario_from_dict(layered_config(PRESET_DIR, PRESETS, name, config, overrides), name)
