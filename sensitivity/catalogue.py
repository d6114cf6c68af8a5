"""Named perturbations of an ascent: what each one changes, in which unit, and its default levels.

Each perturbation names the range of levels it accepts (a take-off mass of -60 % or a heading of 10^6 deg is
no perturbation of this vehicle and launch); a level outside it is refused with the range. A perturbation wraps
the deterministic model (RocketPy's habit): it returns a modified
:class:`~nasp_drake.simulation.evaluate.AscentScenario` and decision vector; the plant and the G&C
are never edited. Level 0 of every perturbation reproduces the unperturbed run exactly.
Default levels follow the thesis sensitivity study (section 9.2, Figs 9.17-9.29).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

from nasp_drake.model.vehicle import model as M

DEG = math.pi / 180.0


@dataclass(frozen=True)
class Perturbation:
    name: str
    unit: str  # unit of the level
    enters: str  # where it enters the simulation
    default_levels: tuple
    apply: Callable  # (scenario, decision, level) -> (scenario, decision)
    accepted: tuple = (-math.inf, math.inf)  # (lowest, highest) level that still describes this vehicle and launch

    def check(self, level: float):
        """A ValueError naming the accepted range when ``level`` lies outside it."""
        lo, hi = self.accepted
        if not (math.isfinite(level) and lo <= level <= hi):
            raise ValueError(f"{self.name} level {level:g} {self.unit} is outside the accepted range [{lo:g}, {hi:g}] "
                             f"{self.unit} ({self.enters})")


def _scenario_field(field, scale=1.0, relative=False):
    def apply(scenario, decision, level):
        if relative:
            return dataclasses.replace(scenario, **{field: getattr(scenario, field) * (1.0 + level / 100.0)}), decision
        return dataclasses.replace(scenario, **{field: getattr(scenario, field) + level * scale}), decision
    return apply


def _bias(*indices, scale=DEG):
    def apply(scenario, decision, level):
        bias = list(scenario.actuator_bias)
        for i in indices:
            bias[i] += level * scale
        return dataclasses.replace(scenario, actuator_bias=tuple(bias)), decision
    return apply


def _decision_field(field):
    def apply(scenario, decision, level):
        return scenario, dataclasses.replace(decision, **{field: getattr(decision, field) + level})
    return apply


SURFACES = (M.U_ELEVON_LEFT, M.U_ELEVON_RIGHT, M.U_RUDDER)
_CATALOGUE = [
    Perturbation("initial_speed", "percent", "take-off ground speed (170 m/s, Table 5.12)", (-10, -5, 5, 10),
                 _scenario_field("speed_scale", relative=True), accepted=(-90.0, 200.0)),
    Perturbation("flight_path_angle", "deg", "take-off flight-path angle (5 deg)", (-1, -0.5, 0.5, 1),
                 _scenario_field("flight_path_angle_offset_rad", DEG), accepted=(-20.0, 20.0)),
    Perturbation("heading", "deg", "take-off heading (eqs 5.15-5.16 / 5.29)", (-1, -0.5, 0.5, 1),
                 _scenario_field("heading_offset_rad", DEG), accepted=(-180.0, 180.0)),
    Perturbation("mass", "percent", "take-off mass (the scenario's; 133,800 kg in the campaign, thesis Table 8.4)", (-10, -5, -2, 2),
                 _scenario_field("mass_scale", relative=True), accepted=(-50.0, 50.0)),
    Perturbation("altitude", "m", "take-off altitude (0 m)", (100, 500, 1000),
                 _scenario_field("altitude_offset_m"), accepted=(0.0, 10000.0)),
    Perturbation("angle_of_attack", "deg", "take-off angle of attack (5 deg, Table 5.13)", (-1, -0.5, 0.5, 1),
                 _scenario_field("alpha_offset_rad", DEG), accepted=(-10.0, 10.0)),
    Perturbation("sideslip", "deg", "take-off sideslip (0 deg)", (-1, -0.5, 0.5, 1),
                 _scenario_field("sideslip_offset_rad", DEG), accepted=(-10.0, 10.0)),
    Perturbation("bank", "deg", "take-off bank (0 deg)", (-1, -0.5, 0.5, 1), _scenario_field("bank_offset_rad", DEG), accepted=(-90.0, 90.0)),
    Perturbation("elevon_left_bias", "deg", "added to the held left-elevon command", (-0.5, -0.1, 0.1, 0.5),
                 _bias(M.U_ELEVON_LEFT), accepted=(-20.0, 20.0)),
    Perturbation("elevon_right_bias", "deg", "added to the held right-elevon command", (-0.5, -0.1, 0.1, 0.5),
                 _bias(M.U_ELEVON_RIGHT), accepted=(-20.0, 20.0)),
    Perturbation("elevon_bias", "deg", "added to both held elevon commands", (-0.5, -0.1, 0.1, 0.5),
                 _bias(M.U_ELEVON_LEFT, M.U_ELEVON_RIGHT), accepted=(-20.0, 20.0)),
    Perturbation("rudder_bias", "deg", "added to the held rudder command", (-0.5, -0.1, 0.1, 0.5), _bias(M.U_RUDDER), accepted=(-20.0, 20.0)),
    Perturbation("surfaces_bias", "deg", "added to both elevons and the rudder", (-0.5, -0.1, 0.1, 0.5),
                 _bias(*SURFACES), accepted=(-20.0, 20.0)),
    Perturbation("tvc_bias", "deg", "added to the held thrust-elevation command", (-0.5, -0.1, 0.1, 0.5),
                 _bias(M.U_THRUST_ELEVATION), accepted=(-25.0, 25.0)),
    Perturbation("equivalence_ratio_bias", "-", "added to the held equivalence ratio", (-0.1, -0.05, 0.05, 0.1),
                 _bias(M.U_EQUIVALENCE_RATIO, scale=1.0), accepted=(-2.0, 2.0)),
    Perturbation("pull_up_altitude", "km", "decision parameter pull_up_altitude_km", (-1, -0.5, 0.5, 1),
                 _decision_field("pull_up_altitude_km"), accepted=(-80.0, 80.0)),
    Perturbation("cutoff_altitude", "km", "decision parameter cutoff_altitude_km", (-2, -1, 1, 2),
                 _decision_field("cutoff_altitude_km"), accepted=(-80.0, 80.0)),
    Perturbation("max_equivalence_ratio", "-", "decision parameter max_equivalence_ratio", (-0.1, -0.05, 0.05, 0.1),
                 _decision_field("max_equivalence_ratio"), accepted=(-2.0, 2.0)),
    # the other decision parameters (thesis Tables 8.7 and 8.12), added to the selection's value
    *[Perturbation(f"gamma_{i}", "deg", f"decision parameter gamma_{i}_deg (flight-path node {i})", (-0.1, 0.1),
                   _decision_field(f"gamma_{i}_deg"), accepted=(-10.0, 10.0)) for i in range(1, 7)],
    *[Perturbation(f"alpha_{i}", "deg", f"decision parameter alpha_{i}_deg (angle-of-attack node {i})", (-0.1, 0.1),
                   _decision_field(f"alpha_{i}_deg"), accepted=(-10.0, 10.0)) for i in range(1, 4)],
    Perturbation("delta_i0", "deg", "decision parameter delta_i0_deg (inclination offset of eq 5.29)", (-0.1, 0.1),
                 _decision_field("delta_i0_deg"), accepted=(-45.0, 45.0)),
    Perturbation("steepness", "-", "decision parameter steepness (sigmoid of eq 5.29)", (-0.1, 0.1),
                 _decision_field("steepness"), accepted=(-5.0, 5.0)),
    Perturbation("x_half", "-", "decision parameter x_half (sigmoid of eq 5.29)", (-0.01, 0.01),
                 _decision_field("x_half"), accepted=(-0.5, 0.5)),
    # the model around the vehicle: an atmosphere denser or thinner than US76 at every altitude
    Perturbation("density", "percent", "US76 density and pressure (AscentScenario.density_scale)", (-10, -5, 5, 10),
                 _scenario_field("density_scale", relative=True), accepted=(-50.0, 100.0)),
]
CATALOGUE = {p.name: p for p in _CATALOGUE}


def get(name: str) -> Perturbation:
    if name not in CATALOGUE:
        raise ValueError(f"unknown perturbation {name!r}; valid names: {', '.join(CATALOGUE)}")
    return CATALOGUE[name]


def apply_all(scenario, decision, levels: dict):
    """Apply several perturbations (name -> level) jointly (Monte-Carlo dispersions)."""
    for name, level in levels.items():
        scenario, decision = get(name).apply(scenario, decision, float(level))
    return scenario, decision
