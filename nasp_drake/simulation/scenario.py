"""The scenario of an ascent and what an ascent produced: the types every path, command and study shares.

:class:`AscentScenario` holds everything but the decision vector: launch time, target orbit, masses, the
initial state (thesis Tables 5.12-5.13) with optional offsets, and actuator biases, so that the optimiser and
the sensitivity sweeps perturb a scenario without touching the plant. :class:`AscentResult` is the outcome of
one ascent on either path (simulation.evaluate for the fast path, simulation.runner for both).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..gnc.decision import Decision, launch_heading
from ..gnc.settings import GncSettings
from ..model import budget as B
from ..model.flight_state import InitialConditions, initial_state
from ..model.mission import MISSION
from ..model.vehicle import model as M
from ..outcome.objectives import AXIAL_LOAD_LIMIT_G0, FAILURE_RULES, INSERTIONS, TargetOrbit, ascent_objectives
from ..model.environment.earth import R_EARTH_MEAN
from ..outcome.insertion import target_altitude_crossing
from ..outcome.termination import FALL_BACK_ALTITUDE_M, REASONS, TARGET_ALTITUDE_REACHED, termination_limits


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
    density_scale: float = 1.0  # [-] multiplies the US76 density and pressure (model.environment_kernel)
    # which runs the objectives fail and penalise (gnc.objectives.failure_code): "strict" = every run that
    # does not reach the target altitude or breaks a Table 8.6 limit by > 2 %; "thesis" = eq 5.14 as printed
    failure_rule: str = "strict"
    # the insertion burn at the target altitude (outcome.objectives.INSERTIONS): "true" = onto the circular orbit
    # (horizontal, in the plane); "thesis" = along the velocity (eq 5.23 as printed)
    insertion: str = "true"

    def __post_init__(self):
        if self.failure_rule not in FAILURE_RULES:
            raise ValueError(f"failure_rule must be one of {', '.join(FAILURE_RULES)}, got {self.failure_rule!r}")
        if self.insertion not in INSERTIONS:
            raise ValueError(f"insertion must be one of {', '.join(INSERTIONS)}, got {self.insertion!r}")
        # the objective (target.inclination) and the heading guidance (settings.target_inclination) aim at one orbit
        if self.target.inclination != self.settings.target_inclination:
            raise ValueError(f"target.inclination ({self.target.inclination} rad) and settings.target_inclination "
                             f"({self.settings.target_inclination} rad) must be the same orbit; replace both")
        if self.settings.update_period != self.dt_s:
            raise ValueError(f"the G&C update period ({self.settings.update_period} s) is the RK4 step dt_s "
                             f"({self.dt_s} s, section 7.2.3): replace both")
        if not (math.isfinite(self.density_scale) and self.density_scale > 0.0):
            raise ValueError(f"density_scale must be a positive finite factor, got {self.density_scale}")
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

    def params(self, vehicle, decision: Decision) -> np.ndarray:
        """The plant's parameter vector (model.P_* layout) of this scenario: the Earth's angle at take-off and the
        atmosphere's density scale."""
        return vehicle.params(self.initial_conditions(decision).earth_rotation_angle(),
                              density_scale=float(self.density_scale))

    def initial_vector(self, decision: Decision) -> np.ndarray:
        s = initial_state(self.initial_conditions(decision))
        return s.state_vector(self.take_off_mass_kg * self.mass_scale)

    def to_record(self) -> dict:
        """Every setting of the scenario as JSON-able values (floats exact through JSON's repr): what run.json
        records as ``scenario``, so that every command that reads a run flies it again as it was made."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "target":
                value = {k: float(v) for k, v in value._asdict().items()}
            elif f.name == "settings":
                value = {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(value).items()}
            elif isinstance(value, tuple):
                value = [float(v) for v in value]
            out[f.name] = value
        return out

    @classmethod
    def from_record(cls, record: dict) -> "AscentScenario":
        """The scenario of :meth:`to_record`; a setting this version does not know is refused by name."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(record) - names)
        if unknown:
            raise ValueError(f"the scenario record has settings this version does not know: {', '.join(unknown)}")
        values = dict(record)
        if "target" in values:
            values["target"] = TargetOrbit(**values["target"])
        if "settings" in values:
            known = {f.name: f for f in dataclasses.fields(GncSettings)}
            bad = sorted(set(values["settings"]) - set(known))
            if bad:
                raise ValueError(f"the scenario record has G&C settings this version does not know: {', '.join(bad)}")
            values["settings"] = GncSettings(**{k: (tuple(v) if isinstance(v, list) else v)
                                                for k, v in values["settings"].items()})
        if "actuator_bias" in values:
            values["actuator_bias"] = tuple(float(v) for v in values["actuator_bias"])
        return cls(**values)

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
    failure_reason: str = ""  # outcome.objectives.FAILURE_REASONS name, "" if the run did not fail
    #: delta-V budget of the flight (nasp_drake.model.budget.budget_summary: terms, totals, closure) [m/s]
    delta_v_budget: dict = field(default_factory=dict)
    insertion: str = "true"  # the insertion rule of f1, f2 and payload_kg (outcome.objectives.INSERTIONS)
    #: the orbit after the insertion (of the final state if the target altitude was not reached), against the target
    node_error_deg: float = float("nan")  # RAAN - target RAAN, wrapped to (-180, 180]
    inclination_error_deg: float = float("nan")  # inclination - target inclination
    plane_error_deg: float = float("nan")  # angle between the orbit's plane and the target plane
    perigee_altitude_m: float = float("nan")  # above the mean sphere
    apogee_altitude_m: float = float("nan")  # above the mean sphere (inf if not bound)
    eccentricity: float = float("nan")
    #: payload_kg less the propellant a 450 s burn spends to turn the plane onto the target plane (eqs 8.9-8.10
    #: generalised to node and inclination error; inclination only for a longitudinal decision); 0 if failed
    exact_orbit_payload_kg: float = 0.0
    payload_true_insertion_kg: float = 0.0  # payload with each insertion rule (0 where that rule fails the run)
    payload_thesis_insertion_kg: float = 0.0
    #: apogee altitude at termination (before the insertion) minus the target altitude [m]: continuous where
    #: the ascent stops reaching the target altitude (the penalty is not)
    apogee_margin_m: float = float("nan")
    #: Table 8.6 limits the run was scored against (dynamic pressure [Pa], heat flux [W/m^2], axial load [g0])
    limits: tuple = (float("nan"),) * 3
    #: [s] when the target altitude was crossed, inside the last RK4 step (outcome.insertion.
    #: target_altitude_crossing): the insertion and the objectives are evaluated there; nan if it was not reached
    insertion_time_s: float = float("nan")

    @property
    def final_altitude_m(self) -> float:
        """Altitude of the final state above the mean sphere [m] (the environment's altitude)."""
        return float(np.linalg.norm(self.final_state[M.X_POSITION:M.X_POSITION + 3])) - R_EARTH_MEAN

    def summary(self) -> dict:
        out = {k: v for k, v in dataclasses.asdict(self).items() if k not in ("trajectory", "final_state")}
        out["final_state"] = [float(v) for v in self.final_state]
        return out

    def constraint_margins(self) -> dict:
        """Continuous constraint margins (positive = satisfied by that much), for local search: the apogee margin
        [m], and the Table 8.6 limits minus the run's maxima (dynamic pressure [Pa], heat flux [W/m^2], axial
        load [g0]). The node and inclination errors [deg] are in the result beside them."""
        q_limit, heat_limit, axial_limit = self.limits
        return {"apogee_margin_m": float(self.apogee_margin_m),
                "dynamic_pressure_margin_pa": float(q_limit - self.max_dynamic_pressure_pa),
                "heat_flux_margin_wm2": float(heat_limit - self.max_heat_flux_wm2),
                "axial_acceleration_margin_g0": float(axial_limit - self.max_axial_acceleration_g0)}

    def outcome_row(self) -> dict:
        """The columns every table of ascents carries (generations, fronts, refinement, reports): objectives,
        payloads, the orbit after the insertion and its accuracy, maxima and constraint margins."""
        return {"f1": float(self.f1), "f2": float(self.f2), "termination_reason": self.termination_reason,
                "failed": bool(self.failed), "failure_reason": self.failure_reason, "payload_kg": float(self.payload_kg),
                "exact_orbit_payload_kg": float(self.exact_orbit_payload_kg),
                "payload_true_insertion_kg": float(self.payload_true_insertion_kg),
                "payload_thesis_insertion_kg": float(self.payload_thesis_insertion_kg), "insertion": self.insertion,
                "node_error_deg": float(self.node_error_deg), "inclination_error_deg": float(self.inclination_error_deg),
                "plane_error_deg": float(self.plane_error_deg), "perigee_altitude_m": float(self.perigee_altitude_m),
                "apogee_altitude_m": float(self.apogee_altitude_m), "eccentricity": float(self.eccentricity),
                "final_altitude_m": float(self.final_altitude_m), "time_s": float(self.time_s),
                "max_dynamic_pressure_pa": float(self.max_dynamic_pressure_pa),
                "max_heat_flux_wm2": float(self.max_heat_flux_wm2),
                "max_axial_acceleration_g0": float(self.max_axial_acceleration_g0), **self.constraint_margins()}


def invalid_outcome_row() -> dict:
    """The outcome_row of an ascent that could not be flown (a decision outside the model's domain): the eq 5.14
    penalty, no payload, nothing measured."""
    nan = float("nan")
    return AscentResult("invalid_decision", nan, 1.0, 1.0, 0.0, True, np.full(M.X_SIZE, nan), {}, nan, nan, nan,
                        failure_reason="invalid_decision", insertion="").outcome_row()


def budget_of(x0, x, integrals, obj) -> dict:
    """The budget table of one flight: the integrals plus the circularisation of its objectives."""
    from ..model.environment.earth import OMEGA_EARTH
    circ = obj.circularisation
    if circ is None:
        return B.budget_summary(integrals, x0, x, OMEGA_EARTH)
    # the thesis's burn adds its size to the speed; the true insertion adds less (it also turns the velocity)
    gain = None if circ.insertion == "thesis" else float(np.linalg.norm(circ.velocity_I)) - float(
        np.linalg.norm(x[M.X_VELOCITY:M.X_VELOCITY + 3]))
    return B.budget_summary(integrals, x0, x, OMEGA_EARTH, circularisation_delta_v=circ.delta_v,
                            velocity_after_circularisation=circ.velocity_I, insertion_speed_gain=gain)


def _result(decision, scenario, code, steps, x, maxima, trajectory=None, budget=None, x0=None) -> AscentResult:
    # the Table 8.6 limits are the ones the guidance enforces (settings), so objective and guidance agree
    limits = (scenario.settings.dynamic_pressure_limit, scenario.settings.heat_flux_limit, AXIAL_LOAD_LIMIT_G0)
    r, v = x[M.X_POSITION:M.X_POSITION + 3].copy(), x[M.X_VELOCITY:M.X_VELOCITY + 3].copy()
    tau = 0.0
    if int(code) == TARGET_ALTITUDE_REACHED:  # the insertion happens where the target altitude is crossed
        tau = target_altitude_crossing(np.ascontiguousarray(x[M.X_POSITION:M.X_POSITION + 3]),
                                       np.ascontiguousarray(x[M.X_VELOCITY:M.X_VELOCITY + 3]),
                                       R_EARTH_MEAN + scenario.target.altitude, scenario.dt_s, r, v)
    obj = ascent_objectives(r, v, x[M.X_MASS], int(code), target=scenario.target, lateral=decision.lateral,
                            take_off_mass=scenario.take_off_mass_kg, empty_mass=scenario.empty_mass_kg,
                            maxima=(float(maxima[0]), float(maxima[1]), float(maxima[2])), limits=limits,
                            rule=scenario.failure_rule, insertion=scenario.insertion)
    reason = REASONS[int(code)] if code != 0 else "duration_reached"
    dv = budget_of(x0, x, budget, obj) if budget is not None and x0 is not None else {}
    return AscentResult(reason, steps * scenario.dt_s, obj.f1, obj.f2, obj.payload_mass, obj.failed, x.copy(),
                        {k: float(v) for k, v in obj.elements._asdict().items()}, float(maxima[0]), float(maxima[1]),
                        float(maxima[2]), trajectory, failure_reason=obj.failure_reason, delta_v_budget=dv,
                        insertion=obj.insertion, **_accuracy_fields(obj), limits=tuple(map(float, limits)),
                        insertion_time_s=(steps * scenario.dt_s - float(tau)) if int(code) == TARGET_ALTITUDE_REACHED
                        else float("nan"))


def _accuracy_fields(obj) -> dict:
    acc, deg = obj.accuracy, math.degrees
    return {"node_error_deg": deg(acc.node_error), "inclination_error_deg": deg(acc.inclination_error),
            "plane_error_deg": deg(acc.plane_error), "perigee_altitude_m": acc.perigee_altitude,
            "apogee_altitude_m": acc.apogee_altitude, "eccentricity": acc.eccentricity,
            "exact_orbit_payload_kg": obj.exact_orbit_payload_mass,
            "payload_true_insertion_kg": obj.payload_true_insertion,
            "payload_thesis_insertion_kg": obj.payload_thesis_insertion, "apogee_margin_m": obj.apogee_margin}
