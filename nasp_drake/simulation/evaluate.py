"""Evaluate ascents on the fast path: one decision vector, or a batch on all cores.

:class:`AscentScenario` holds everything but the decision vector: launch time, target orbit,
masses, the initial state (thesis Tables 5.12-5.13) with optional offsets, and actuator biases,
so that the optimiser and the sensitivity sweeps perturb a scenario without touching the plant.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import numba
from numba import njit, prange

from ..gnc.decision import Decision, launch_heading
from ..model.flight_state import InitialConditions, initial_state
from ..gnc import layout as C
from ..gnc.settings import GncSettings
from ..outcome.objectives import AXIAL_LOAD_LIMIT_G0, FAILURE_RULES, TargetOrbit, ascent_objectives
from ..model.mission import MISSION
from ..model.vehicle import model as M
from ..model.vehicle.bundle import new_aero_point
from ..model import budget as B
from .fast import LOG_BUDGET, LOG_CMD, LOG_SIZE, LOG_T, LOG_U, LOG_X, MAX_SIZE, simulate_closed_loop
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
        return np.concatenate([s.position_I, s.velocity_I, s.quaternion_I_B, s.body_rate_B,
                               [self.take_off_mass_kg * self.mass_scale]])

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


def evaluate(decision: Decision, scenario: AscentScenario, vehicle, trajectory=False, log_every=10) -> AscentResult:
    """One ascent on the fast path; ``trajectory=True`` adds the decimated trajectory (simulate's columns)."""
    from ..model.flight_state import FC_SIZE, flight_condition
    from .trajectory import trajectory_row

    params = vehicle.params(scenario.initial_conditions(decision).earth_rotation_angle())
    gnc = decision.gnc(scenario.settings)
    n_steps = int(round(scenario.duration_s / scenario.dt_s))
    bias = np.asarray(scenario.actuator_bias, dtype=float)
    x0 = scenario.initial_vector(decision)
    code, steps, x, u, phase, maxima, log, budget = simulate_closed_loop(
        x0, np.zeros(M.U_SIZE), scenario.dt_s, n_steps, 1, params, gnc,
        vehicle.bundle, scenario.limits(), log_every if trajectory else n_steps + 1, bias)
    df = None
    if trajectory:
        rows = []
        env, loads, fc = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(FC_SIZE)
        point = new_aero_point()
        for rec in log:
            t, xs, us, cmd = rec[LOG_T], rec[LOG_X:LOG_U], rec[LOG_U:LOG_CMD], rec[LOG_CMD:LOG_BUDGET]
            M.environment_kernel(xs, params, env)
            M.vehicle_loads(xs, us + bias, env, params, vehicle.bundle, point, loads)
            flight_condition(t, xs, env, loads, params, fc)
            row = trajectory_row(t, xs, fc, us + bias, params[M.P_MU])
            row["phase"] = C.PHASE_NAMES[int(cmd[C.C_PHASE])]
            row["gamma_ref_deg"] = math.degrees(cmd[C.C_GAMMA_REF])
            row["heading_ref_deg"] = math.degrees(cmd[C.C_HEADING_REF])
            row["alpha_cmd_deg"] = math.degrees(cmd[C.C_ALPHA_CMD])
            row["bank_cmd_deg"] = math.degrees(cmd[C.C_BANK_CMD])
            row.update(zip(B.BUDGET_NAMES, map(float, rec[LOG_BUDGET:LOG_SIZE])))
            rows.append(row)
        df = pd.DataFrame(rows)
    return _result(decision, scenario, code, steps, x, maxima, df, budget=budget, x0=x0)


@njit(parallel=True, cache=True)
def _batch(x0s, gncs, params_all, dt, n_steps, veh, term, bias):
    n = x0s.shape[0]
    codes = np.zeros(n, dtype=np.int64)
    steps = np.zeros(n, dtype=np.int64)
    finals = np.empty_like(x0s)
    maxima = np.empty((n, MAX_SIZE))
    budgets = np.empty((n, B.B_SIZE))
    for i in prange(n):
        code, st, x, u, phase, mx, log, bud = simulate_closed_loop(
            x0s[i], np.zeros(M.U_SIZE), dt, n_steps, 1, params_all[i], gncs[i], veh, term, n_steps + 1, bias)
        codes[i] = code
        steps[i] = st
        finals[i] = x
        maxima[i] = mx
        budgets[i] = bud
    return codes, steps, finals, maxima, budgets


#: ascents handed to a thread at a time: ascents differ in length by 100x (a failure after 30 s against an
#: ascent to orbit after 2600 s), so the batch is scheduled dynamically, one ascent at a time
BATCH_CHUNK_SIZE = 1


def evaluate_batch(decisions, scenario: AscentScenario, vehicle, lateral=False) -> list[AscentResult]:
    """Many ascents in parallel on all cores (numba prange); the results do not depend on the thread count.

    ``decisions``: an (N, n) array of decision vectors (decision.py layout) or a list of Decision.
    """
    if isinstance(decisions, np.ndarray) or (len(decisions) and not isinstance(decisions[0], Decision)):
        decisions = [Decision.from_vector(v, lateral=lateral) for v in np.atleast_2d(np.asarray(decisions, float))]
    if not decisions:
        return []
    x0s = np.array([scenario.initial_vector(d) for d in decisions])
    gncs = np.array([d.gnc(scenario.settings) for d in decisions])
    params_all = np.array([vehicle.params(scenario.initial_conditions(d).earth_rotation_angle()) for d in decisions])
    n_steps = int(round(scenario.duration_s / scenario.dt_s))
    with numba.parallel_chunksize(BATCH_CHUNK_SIZE):
        codes, steps, finals, maxima, budgets = _batch(x0s, gncs, params_all, scenario.dt_s, n_steps, vehicle.bundle,
                                              scenario.limits(), np.asarray(scenario.actuator_bias, dtype=float))
    return [_result(d, scenario, codes[i], steps[i], finals[i], maxima[i], budget=budgets[i], x0=x0s[i])
            for i, d in enumerate(decisions)]
