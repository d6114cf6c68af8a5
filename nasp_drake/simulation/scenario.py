"""The scenario of an ascent and what an ascent produced: the types every path, command and study shares.

:class:`AscentScenario` holds everything but the decision vector: launch time, target orbit, masses, the
initial state (thesis Tables 5.12-5.13) with optional offsets, and actuator biases, so that the optimiser and
the sensitivity sweeps perturb a scenario without touching the plant. :class:`AscentResult` is the outcome of
one ascent on either path (simulation.evaluate for the fast path, simulation.runner for both).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..gnc.decision import Decision, launch_heading
from ..gnc.settings import GncSettings
from ..model import budget as B
from ..model.flight_state import InitialConditions, initial_state
from ..model.mission import MISSION
from ..model.vehicle import model as M
from ..outcome.objectives import AXIAL_LOAD_LIMIT_G0, FAILURE_RULES, TargetOrbit, ascent_objectives
from ..outcome.termination import FALL_BACK_ALTITUDE_M, REASONS, termination_limits


@dataclass(frozen=True)
class AscentScenario:
    """Everything of an ascent but the decision vector (SI units, radians)."""

    launch_time_s: float = 0.0  # [s] t0 (thesis Table 8.10), sets the Earth's orientation at take-off
    target: TargetOrbit = TargetOrbit()  # target orbit of Table 8.11 (RAAN 306 deg)
    take_off_mass_kg: float = MISSION.masses.take_off_mass_kg  # [kg] default preset (mission.MASS_PRESETS)
    empty_mass_kg: float = MISSION.masses.empty_mass_kg  # [kg] default preset (mission.MASS_PRESETS)
    duration_s: float = MISSION.limits.duration_max_s  # [s] time limit of Table 5.11
    dt_s: float = 0.1  # [s] RK4 step = G&C period (section 7.2.3)
    settings: GncSettings = GncSettings()  # gains and limits of chapter 6
    # initial-state offsets (sensitivity studies); zero reproduces Tables 5.12-5.13
    speed_scale: float = 1.0  # [-] multiplies the 170 m/s take-off ground speed
    flight_path_angle_offset_rad: float = 0.0  # [rad]
    heading_offset_rad: float = 0.0  # [rad] added to the launch heading of eqs 5.15-5.16 / 5.29
    altitude_offset_m: float = 0.0  # [m]
    alpha_offset_rad: float = 0.0  # [rad]
    sideslip_offset_rad: float = 0.0  # [rad]
    bank_offset_rad: float = 0.0  # [rad]
    mass_scale: float = 1.0  # [-] multiplies the take-off mass (the objectives keep the nominal one)
    actuator_bias: tuple = (0.0,) * 9  # added to the held commands before the plant (model.U_* order)
    # which runs the objectives fail and penalise (gnc.objectives.failure_code): "strict" = every run that
    # does not reach the target altitude or breaks a Table 8.6 limit by > 2 %; "thesis" = eq 5.14 as printed
    failure_rule: str = "strict"

    def __post_init__(self):
        if self.failure_rule not in FAILURE_RULES:
            raise ValueError(f"failure_rule must be one of {', '.join(FAILURE_RULES)}, got {self.failure_rule!r}")
        # the objective (target.inclination) and the heading guidance (settings.target_inclination) aim at one orbit
        if self.target.inclination != self.settings.target_inclination:
            raise ValueError(f"target.inclination ({self.target.inclination} rad) and settings.target_inclination "
                             f"({self.settings.target_inclination} rad) must be the same orbit; replace both")
        if not 0.0 < self.empty_mass_kg < self.take_off_mass_kg:
            raise ValueError(f"masses must satisfy 0 < empty ({self.empty_mass_kg} kg) < take-off "
                             f"({self.take_off_mass_kg} kg)")

    def initial_conditions(self, decision: Decision) -> InitialConditions:
        base = InitialConditions()
        return dataclasses.replace(
            base, launch_time=self.launch_time_s, altitude=base.altitude + self.altitude_offset_m,
            ground_speed=base.ground_speed * self.speed_scale,
            flight_path_angle=base.flight_path_angle + self.flight_path_angle_offset_rad,
            heading=launch_heading(decision, base.latitude, self.settings) + self.heading_offset_rad,
            angle_of_attack=base.angle_of_attack + self.alpha_offset_rad,
            sideslip=base.sideslip + self.sideslip_offset_rad, bank=base.bank + self.bank_offset_rad)

    def initial_vector(self, decision: Decision) -> np.ndarray:
        s = initial_state(self.initial_conditions(decision))
        return s.state_vector(self.take_off_mass_kg * self.mass_scale)

    def limits(self) -> np.ndarray:
        # an ascent that falls back from an apogee below the target ends there (termination.APOGEE_BELOW_TARGET)
        return termination_limits(mass_min_kg=self.empty_mass_kg, duration_max_s=self.duration_s,
                                  fall_back_altitude_m=FALL_BACK_ALTITUDE_M)


@dataclass
class AscentResult:
    """Outcome of one ascent. ``failed`` (with ``failure_reason``) says the objectives carry the eq 5.14
    penalty (f1 = f2 = 1, payload 0); every run that did not fail has f1 < 1 and a positive payload."""

    termination_reason: str
    time_s: float
    f1: float
    f2: float
    payload_kg: float
    failed: bool
    final_state: np.ndarray
    kepler_after_circularisation: dict
    max_dynamic_pressure_pa: float
    max_heat_flux_wm2: float
    max_axial_acceleration_g0: float
    trajectory: pd.DataFrame | None = field(default=None, repr=False)
    failure_reason: str = ""  # gnc.objectives.FAILURE_REASONS name, "" if the run did not fail
    #: delta-V budget of the flight (nasp_drake.model.budget.budget_summary: terms, totals, closure) [m/s]
    delta_v_budget: dict = field(default_factory=dict)

    @property
    def final_altitude_m(self) -> float:
        """Altitude of the final state above the mean sphere [m] (the environment's altitude)."""
        from ..model.environment.earth import R_EARTH_MEAN
        return float(np.linalg.norm(self.final_state[M.X_POSITION:M.X_POSITION + 3])) - R_EARTH_MEAN

    def summary(self) -> dict:
        out = {k: v for k, v in dataclasses.asdict(self).items() if k not in ("trajectory", "final_state")}
        out["final_state"] = [float(v) for v in self.final_state]
        return out


def budget_of(x0, x, integrals, obj) -> dict:
    """The budget table of one flight: the integrals plus the circularisation of its objectives."""
    from ..model.environment.earth import OMEGA_EARTH
    circ = obj.circularisation
    return B.budget_summary(integrals, x0, x, OMEGA_EARTH, circularisation_delta_v=(circ.delta_v if circ is not None else 0.0),
                            velocity_after_circularisation=(circ.velocity_I if circ is not None else None))


def _result(decision, scenario, code, steps, x, maxima, trajectory=None, budget=None, x0=None) -> AscentResult:
    # the Table 8.6 limits are the ones the guidance enforces (settings), so objective and guidance agree
    limits = (scenario.settings.dynamic_pressure_limit, scenario.settings.heat_flux_limit, AXIAL_LOAD_LIMIT_G0)
    obj = ascent_objectives(x[M.X_POSITION:M.X_POSITION + 3], x[M.X_VELOCITY:M.X_VELOCITY + 3], x[M.X_MASS], int(code), target=scenario.target, lateral=decision.lateral,
                            take_off_mass=scenario.take_off_mass_kg, empty_mass=scenario.empty_mass_kg,
                            maxima=(float(maxima[0]), float(maxima[1]), float(maxima[2])), limits=limits,
                            rule=scenario.failure_rule)
    reason = REASONS[int(code)] if code != 0 else "duration_reached"
    dv = budget_of(x0, x, budget, obj) if budget is not None and x0 is not None else {}
    return AscentResult(reason, steps * scenario.dt_s, obj.f1, obj.f2, obj.payload_mass, obj.failed, x.copy(),
                        {k: float(v) for k, v in obj.elements._asdict().items()}, float(maxima[0]), float(maxima[1]),
                        float(maxima[2]), trajectory, failure_reason=obj.failure_reason, delta_v_budget=dv)
