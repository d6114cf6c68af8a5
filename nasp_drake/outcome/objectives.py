"""Objectives of the ascent optimisation (thesis sections 5.3.2 and 5.3.4): circularisation, f1, f2, payload.

Evaluation order at the end of a run (what :func:`ascent_objectives` does):

1. if the run reached the target altitude, an impulsive circularisation burn
   (eqs 5.22-5.23) updates the velocity, the mass and the Kepler elements;
2. f1, the normalised propellant used (eq 5.17), from the mass after the burn;
3. f2, the RMS distance to the target orbit: altitude, speed and eccentricity for the
   longitudinal problem (eqs 5.18-5.20), plus inclination and RAAN with lateral motion
   (eqs 5.30-5.35);
4. a failed run gets f1 = f2 = 1 (eq 5.14), by one of two rules (:func:`failure_code`):
   ``"strict"`` (default) fails every run that does not reach the target altitude or breaks a
   Table 8.6 limit by more than 2 %; ``"thesis"`` fails, as section 5.2.3, only the runs that hit
   the ground, leave the alpha range or reach twice a Table 8.6 limit. Under both rules a run
   left at the empty mass after the circularisation is failed (no payload);
5. the available payload (eq 8.2) follows from f1: positive for every run that did not fail,
   exactly 0 for a failed one (so a payload of 0 and f1 = 1 always mean "failed").

Circularisation (eqs 5.22-5.23). The burn is impulsive and along the inertial velocity
(the thesis: "done in the same direction as the velocity vector"). Its size is
Delta V_req = V_circ(r) - |v_I|, V_circ(r) = sqrt(mu / r) at the current radius, so after it
the inertial speed is exactly circular; the inertial flight-path angle at cut-off is left
as it is, so a non-zero angle leaves an eccentric orbit (e = |sin gamma_I| when the speed
is circular, a = r) - the loss of effectiveness the thesis notes (section 8.2.2). If the
vehicle is faster than circular the same rule brakes (Delta V_req < 0); the propellant
follows from |Delta V_req|. The propellant comes from the rocket equation with
Isp = 465 s (eq 5.22). If it would take the mass below the empty mass, the burn is cut to
the largest possible Delta V = Isp g0 ln(m / m_empty) (eq 5.23), the mass ends at the
empty mass, and the shortfall shows up in f2 through the final speed (the thesis: the
maximum Delta V "is computed and added to the target orbit objective"). A burn along the
velocity keeps the orbital plane: inclination and RAAN do not change (section 8.2.2).

Masses. The thesis is inconsistent: take-off mass 136,079 kg (section 4.2) or 133,800 kg
(Table 8.4); empty mass 59,968 kg (section 4.2) or 58,968 kg (Tables 5.3, 5.11, 8.5).
The defaults here are the vehicle data of section 4.2 (136,079 kg and 59,968 kg, also the
simulation's termination default); every kernel takes the masses as arguments.

Typos resolved. Eq 5.34 labels f_i "f_normalized velocity"; it is the normalised
inclination. Eq 5.33 lost its left side: f_e = e, "taken as is" (section 5.2.2), the target
being circular. Eq 5.35 is implemented as printed (Omega_target - Omega if
Omega >= Omega_target - pi, else Omega_target - (Omega + 2 pi), over pi), which maps the
difference into (-pi, pi] for the thesis's target of 306 deg and Omega in [0, 2 pi); the
mirror branch Omega > Omega_target + pi (only reachable for targets below 180 deg) is
added so the rule is a wrap for any target. Eqs 5.19/5.20 normalise by the distance from
the initial state; the thesis does not say whether V_initial is the ground (170 m/s,
Table 5.12) or the inertial speed: it is an argument, default 170 m/s.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..model.environment.earth import G0, MU_EARTH, R_EARTH_MEAN
from ..model.orbit import KEP_SIZE, KeplerElements, cartesian_to_kepler_kernel
from . import termination as T
from .insertion import (INSERTION_SPECIFIC_IMPULSE, apsis_altitudes, circularisation_kernel, exact_orbit_payload,
                        inclination_error, node_error, plane_change_angle, true_insertion_kernel)
from ..model import mission

#: Take-off mass m_MTOW [kg] (section 4.2; Table 8.4 gives 133,800 kg).
TAKE_OFF_MASS = mission.TAKE_OFF_MASS_KG
#: Empty mass m_OEW [kg] (section 4.2; Tables 5.3, 5.11 give 58,968 kg).
EMPTY_MASS = mission.EMPTY_MASS_KG
#: Specific impulse of the insertion rocket [s] (section 5.3.2, after Mooij 1998).
CIRCULARISATION_SPECIFIC_IMPULSE = INSERTION_SPECIFIC_IMPULSE
#: the insertion rules (AscentScenario.insertion, ``--insertion``): "true" (default) puts the vehicle on the circular
#: orbit at its radius, horizontal and in its plane (outcome.insertion.true_insertion_kernel); "thesis" burns along
#: the velocity to the circular speed (eq 5.23 as printed; an ascent still climbing keeps e = |sin gamma|)
INSERTIONS = ("true", "thesis")
#: Objective value of a failed run (eq 5.14).
PENALTY_OBJECTIVE = 1.0
#: Table 8.6 inequality constraints: dynamic pressure [Pa], heat flux [W/m^2], axial load [g0].
DYNAMIC_PRESSURE_LIMIT = 95.0e3
HEAT_FLUX_LIMIT = 8.0e6
AXIAL_LOAD_LIMIT_G0 = 1.0
#: strict rule: a Table 8.6 limit may be exceeded by this fraction (guidance overshoot) before the run fails
LIMIT_TOLERANCE = 0.02
#: thesis rule (eq 5.14): a Table 8.6 limit fails the run when it reaches this multiple of its value
THESIS_LIMIT_FACTOR = 2.0
#: the two failure rules (:func:`failure_code`); "strict" is the default
FAILURE_RULES = ("strict", "thesis")
#: failure codes and their names (the ``failure_reason`` column; "" for a run that did not fail)
(FAIL_NONE, FAIL_NON_FINITE, FAIL_GROUND, FAIL_ALPHA, FAIL_PROPELLANT, FAIL_DYNAMIC_PRESSURE, FAIL_HEAT_FLUX,
 FAIL_AXIAL_LOAD, FAIL_TARGET_NOT_REACHED) = range(9)
FAILURE_REASONS = {
    FAIL_NONE: "",
    FAIL_NON_FINITE: "non_finite_state",
    FAIL_GROUND: "altitude_below_surface",
    FAIL_ALPHA: "alpha_out_of_range",
    FAIL_PROPELLANT: "propellant_exhausted",
    FAIL_DYNAMIC_PRESSURE: "dynamic_pressure_limit",
    FAIL_HEAT_FLUX: "heat_flux_limit",
    FAIL_AXIAL_LOAD: "axial_load_limit",
    FAIL_TARGET_NOT_REACHED: "target_altitude_not_reached",
}
#: Target orbit of Tables 5.10 / 8.11.
TARGET_ALTITUDE = mission.TARGET_ALTITUDE_M  # [m]
TARGET_SPEED = mission.TARGET_SPEED_MS  # [m/s] eq 5.21: 7836.3 m/s
TARGET_INCLINATION = mission.TARGET_INCLINATION_RAD  # [rad]
TARGET_RAAN = mission.TARGET_RAAN_RAD  # [rad]
#: Initial state used to normalise f_h and f_V (Table 5.12: 0 km, 170 m/s).
INITIAL_ALTITUDE = 0.0  # [m]
INITIAL_SPEED = 170.0  # [m/s]


# ---------------------------------------------------------------- kernels: circularisation (eqs 5.22-5.23)








# ---------------------------------------------------------------- kernels: objectives


@njit(cache=True)
def fuel_objective(mass, take_off_mass=TAKE_OFF_MASS, empty_mass=EMPTY_MASS):
    """f1 = (m_MTOW - m) / (m_MTOW - m_OEW) (eq 5.17): 0 for no propellant used, 1 for all of it."""
    return (take_off_mass - mass) / (take_off_mass - empty_mass)


@njit(cache=True)
def payload_mass(f1, take_off_mass=TAKE_OFF_MASS, empty_mass=EMPTY_MASS):
    """Available payload [kg] (eq 8.2): (1 - f1)(m_MTOW - m_OEW), the propellant left over."""
    return (1.0 - f1) * (take_off_mass - empty_mass)


@njit(cache=True)
def normalised_shortfall(target, achieved, initial):
    """(target - achieved) / (target - initial) (eqs 5.19, 5.20, 5.31, 5.32)."""
    return (target - achieved) / (target - initial)


@njit(cache=True)
def inclination_objective(target_inclination, inclination):
    """f_i = (i_target - i) / i_target (eq 5.34, "normalised inclination"; i_target > 0)."""
    return (target_inclination - inclination) / target_inclination


@njit(cache=True)
def raan_objective(target_raan, raan):
    """f_Omega of eq 5.35: the RAAN difference wrapped into (-pi, pi], over pi.

    (Omega_t - Omega) / pi if Omega >= Omega_t - pi; (Omega_t - (Omega + 2 pi)) / pi if
    Omega < Omega_t - pi (eq 5.35); (Omega_t - (Omega - 2 pi)) / pi if Omega > Omega_t + pi
    (mirror branch, unreachable for the thesis target of 306 deg with Omega in [0, 2 pi)).
    """
    if raan < target_raan - math.pi:
        return (target_raan - (raan + 2.0 * math.pi)) / math.pi
    if raan > target_raan + math.pi:
        return (target_raan - (raan - 2.0 * math.pi)) / math.pi
    return (target_raan - raan) / math.pi


@njit(cache=True)
def target_orbit_objective_longitudinal(
    altitude, speed, eccentricity, target_altitude, target_speed, initial_altitude, initial_speed
):
    """f2 = sqrt((f_h^2 + f_V^2 + f_e^2) / 3) (eqs 5.18-5.20), f_e = e."""
    f_h = normalised_shortfall(target_altitude, altitude, initial_altitude)
    f_v = normalised_shortfall(target_speed, speed, initial_speed)
    return math.sqrt((f_h * f_h + f_v * f_v + eccentricity * eccentricity) / 3.0)


@njit(cache=True)
def target_orbit_objective_lateral(
    altitude,
    speed,
    eccentricity,
    inclination,
    raan,
    target_altitude,
    target_speed,
    target_inclination,
    target_raan,
    initial_altitude,
    initial_speed,
):
    """f2 = sqrt((f_h^2 + f_V^2 + f_e^2 + f_i^2 + f_Omega^2) / 5) (eqs 5.30-5.35)."""
    f_h = normalised_shortfall(target_altitude, altitude, initial_altitude)
    f_v = normalised_shortfall(target_speed, speed, initial_speed)
    f_i = inclination_objective(target_inclination, inclination)
    f_raan = raan_objective(target_raan, raan)
    return math.sqrt(
        (f_h * f_h + f_v * f_v + eccentricity * eccentricity + f_i * f_i + f_raan * f_raan) / 5.0
    )


@njit(cache=True)
def is_failed_run(termination_code):
    """Whether the termination alone earns the eq 5.14 penalty: ground, alpha range or a non-finite state.

    The termination part of the thesis rule (section 5.2.3); :func:`failure_code` adds the
    Table 8.6 limits, the propellant and (strict rule) the target altitude.
    """
    return (
        termination_code == T.ALTITUDE_BELOW_MINIMUM
        or termination_code == T.ALPHA_BELOW_MINIMUM
        or termination_code == T.ALPHA_ABOVE_MAXIMUM
        or termination_code == T.NON_FINITE_STATE
    )


@njit(cache=True)
def _beyond(value, bound, inclusive):
    return value >= bound if inclusive else value > bound


@njit(cache=True)
def failure_code(termination_code, max_dynamic_pressure, max_heat_flux, max_axial_load, dynamic_pressure_limit,
                 heat_flux_limit, axial_load_limit, mass_final, empty_mass, thesis_rule):
    """Why a run is failed (a ``FAIL_*`` code; FAIL_NONE if it is not), by one of the two rules below.

    thesis (eq 5.14, section 5.2.3): the altitude went below the surface, alpha left its range,
    or a Table 8.6 limit (dynamic pressure [Pa], heat flux [W/m^2], axial load [g0]) reached
    twice its value. strict (the default): also every run that does not reach the target
    altitude (time limit, empty mass) and every Table 8.6 limit broken by more than
    LIMIT_TOLERANCE (2 %). Both rules fail a run whose mass after the circularisation is at the
    empty mass: it has no payload (eq 8.2 gives 0 or less) and its f1 is already the penalty's 1.
    """
    if termination_code == T.NON_FINITE_STATE:
        return FAIL_NON_FINITE
    if termination_code == T.ALTITUDE_BELOW_MINIMUM:
        return FAIL_GROUND
    if termination_code == T.ALPHA_BELOW_MINIMUM or termination_code == T.ALPHA_ABOVE_MAXIMUM:
        return FAIL_ALPHA
    if termination_code == T.MASS_BELOW_EMPTY or mass_final <= empty_mass:
        return FAIL_PROPELLANT
    # thesis: "reached twice its value" (>=); strict: "beyond the tolerance" (>)
    factor = THESIS_LIMIT_FACTOR if thesis_rule else 1.0 + LIMIT_TOLERANCE
    if _beyond(max_dynamic_pressure, factor * dynamic_pressure_limit, thesis_rule):
        return FAIL_DYNAMIC_PRESSURE
    if _beyond(max_heat_flux, factor * heat_flux_limit, thesis_rule):
        return FAIL_HEAT_FLUX
    if _beyond(max_axial_load, factor * axial_load_limit, thesis_rule):
        return FAIL_AXIAL_LOAD
    if not thesis_rule and termination_code != T.TARGET_ALTITUDE_REACHED:
        return FAIL_TARGET_NOT_REACHED
    return FAIL_NONE


@njit(cache=True)
def penalised_objectives(f1, f2, failed):
    """(f1, f2), or (1, 1) for a failed run (eq 5.14)."""
    if failed:
        return PENALTY_OBJECTIVE, PENALTY_OBJECTIVE
    return f1, f2


# ---------------------------------------------------------------- friendly API


class Circularisation(NamedTuple):
    """Outcome of the impulsive circularisation (eqs 5.22-5.23); SI units."""

    delta_v_required: float  # [m/s] V_circ(r) - |v_I|, signed
    delta_v: float  # [m/s] signed change made (eq 5.23 maximum if propellant-limited)
    propellant_mass: float  # [kg] burnt
    mass_final: float  # [kg] after the burn
    propellant_limited: bool  # the burn was cut short by the empty mass
    velocity_I: np.ndarray  # [m/s] inertial velocity after the burn
    elements: KeplerElements  # after the burn
    insertion: str = "thesis"  # the rule of the burn (INSERTIONS)


class Accuracy(NamedTuple):
    """How far the orbit (after the insertion, if any) is from the target orbit; SI units and radians."""

    node_error: float  # [rad] RAAN - target RAAN, wrapped to (-pi, pi]
    inclination_error: float  # [rad] inclination - target inclination
    plane_error: float  # [rad] angle between the orbit's plane and the target plane
    perigee_altitude: float  # [m] above the mean sphere
    apogee_altitude: float  # [m] above the mean sphere (inf when not bound)
    eccentricity: float  # [-]


class TargetOrbit(NamedTuple):
    """Target orbit (Tables 5.10 / 8.11) and the initial state that normalises f_h and f_V."""

    altitude: float = TARGET_ALTITUDE  # [m] 120 km
    speed: float = TARGET_SPEED  # [m/s] circular at 120 km, 7836.3 m/s (eq 5.21)
    inclination: float = TARGET_INCLINATION  # [rad] 45 deg
    raan: float = TARGET_RAAN  # [rad] 306 deg
    initial_altitude: float = INITIAL_ALTITUDE  # [m] Table 5.12
    initial_speed: float = INITIAL_SPEED  # [m/s] Table 5.12


class AscentObjectives(NamedTuple):
    """Objectives of one run; f1, f2 already penalised if the run failed."""

    f1: float  # [-] normalised propellant used (eq 5.17)
    f2: float  # [-] target-orbit objective (eq 5.18 or 5.30)
    payload_mass: float  # [kg] eq 8.2 (of the penalised f1)
    failed: bool  # eq 5.14 penalty applied
    mass_final: float  # [kg] after the circularisation, if any
    altitude: float  # [m] at termination
    speed: float  # [m/s] inertial, after the circularisation, if any
    elements: KeplerElements  # after the circularisation, if any
    circularisation: Circularisation | None  # None unless the target altitude was reached
    failure_reason: str = ""  # FAILURE_REASONS name of the failure, "" if the run did not fail
    insertion: str = "true"  # the insertion rule of f1, f2 and payload_mass (INSERTIONS)
    accuracy: Accuracy | None = None  # of the orbit after the insertion (of the final state if none)
    #: [kg] payload_mass less the propellant a 450 s burn spends to turn the orbit's plane onto the target plane
    #: (eqs 8.9-8.10 generalised: node and inclination error together; inclination alone when not lateral); 0 if
    #: failed; negative when the plane change costs more than the payload
    exact_orbit_payload_mass: float = 0.0
    payload_true_insertion: float = 0.0  # [kg] the payload with each insertion rule (0 if failed with it)
    payload_thesis_insertion: float = 0.0
    #: [m] apogee altitude of the orbit at termination (before any insertion) minus the target altitude: how
    #: far an ascent that coasts short is from reaching it (continuous across that edge, unlike the penalty)
    apogee_margin: float = 0.0


def _vector3(value, name):
    arr = np.ascontiguousarray(value, dtype=float)
    if arr.shape != (3,):
        raise ValueError(f"{name} must be a 3-vector, got shape {arr.shape}")
    return arr


def circularise(
    position_I,
    velocity_I,
    mass,
    empty_mass=EMPTY_MASS,
    specific_impulse=CIRCULARISATION_SPECIFIC_IMPULSE,
    mu=MU_EARTH,
    g0=G0,
    insertion="thesis",
) -> Circularisation:
    """The impulsive insertion burn at the current radius: ``"thesis"``, along the inertial velocity to the circular
    speed (eqs 5.22-5.23); ``"true"``, to the circular orbit (horizontal, in the plane: outcome.insertion)."""
    if insertion not in INSERTIONS:
        raise ValueError(f"insertion must be one of {', '.join(INSERTIONS)}, got {insertion!r}")
    r = _vector3(position_I, "position_I")
    v = _vector3(velocity_I, "velocity_I")
    v_out = np.empty(3)
    kepler = np.empty(KEP_SIZE)
    if insertion == "thesis":
        required, applied, mass_final, limited = circularisation_kernel(
            r, v, float(mass), float(empty_mass), float(specific_impulse), float(mu), float(g0), v_out, kepler)
    else:
        required, applied, mass_final = true_insertion_kernel(
            r, v, float(mass), float(empty_mass), float(specific_impulse), float(mu), float(g0), v_out, kepler)
        limited = bool(applied < required)
    return Circularisation(
        float(required),
        float(applied),
        float(mass) - float(mass_final),
        float(mass_final),
        bool(limited),
        v_out,
        KeplerElements(*(float(x) for x in kepler)),
        insertion,
    )


def orbit_accuracy(elements: KeplerElements, target: "TargetOrbit", mu=MU_EARTH) -> Accuracy:
    """Node, inclination and plane errors and the apsides of ``elements`` against ``target``."""
    perigee, apogee = apsis_altitudes(float(elements.semi_major_axis), float(elements.eccentricity), float(mu),
                                      R_EARTH_MEAN)
    return Accuracy(float(node_error(float(elements.raan), float(target.raan))),
                    float(inclination_error(float(elements.inclination), float(target.inclination))),
                    float(plane_change_angle(float(elements.inclination), float(elements.raan),
                                             float(target.inclination), float(target.raan))),
                    float(perigee), float(apogee), float(elements.eccentricity))


def ascent_objectives(
    position_I,
    velocity_I,
    mass,
    termination_code,
    target: TargetOrbit = TargetOrbit(),
    lateral=True,
    take_off_mass=TAKE_OFF_MASS,
    empty_mass=EMPTY_MASS,
    specific_impulse=CIRCULARISATION_SPECIFIC_IMPULSE,
    mu=MU_EARTH,
    g0=G0,
    maxima=(0.0, 0.0, 0.0),
    limits=(DYNAMIC_PRESSURE_LIMIT, HEAT_FLUX_LIMIT, AXIAL_LOAD_LIMIT_G0),
    rule="strict",
    insertion="true",
) -> AscentObjectives:
    """f1, f2 and payload of a run that ended in inertial state (position [m], velocity [m/s], mass [kg]).

    ``termination_code`` is a ``simulation.termination`` code: TARGET_ALTITUDE_REACHED
    triggers the insertion burn of rule ``insertion`` (INSERTIONS). ``maxima`` are the run's largest dynamic
    pressure [Pa], heat flux [W/m^2] and axial load [g0], checked against ``limits`` (Table 8.6) by the failure
    ``rule`` ("strict" or "thesis", :func:`failure_code`); a failure gets the eq 5.14 penalty.
    ``lateral`` selects eq 5.30 (with inclination and RAAN) over eq 5.18. The payload with the other insertion
    rule, the orbit's accuracy and the payload to the exact target orbit come with the result.
    """
    r = _vector3(position_I, "position_I")
    v = _vector3(velocity_I, "velocity_I")
    if not target.inclination > 0.0 and lateral:
        raise ValueError("eq 5.34 normalises by the target inclination: it must be positive")
    if rule not in FAILURE_RULES:
        raise ValueError(f"failure rule must be one of {', '.join(FAILURE_RULES)}, got {rule!r}")
    if insertion not in INSERTIONS:
        raise ValueError(f"insertion must be one of {', '.join(INSERTIONS)}, got {insertion!r}")
    kepler = np.empty(KEP_SIZE)
    cartesian_to_kepler_kernel(r, v, float(mu), kepler)
    at_termination = KeplerElements(*(float(x) for x in kepler))
    apogee_margin = float(apsis_altitudes(at_termination.semi_major_axis, at_termination.eccentricity, float(mu),
                                          R_EARTH_MEAN)[1]) - float(target.altitude)
    altitude = float(np.linalg.norm(r)) - R_EARTH_MEAN

    def outcome(burn):
        """(f1, f2, payload, failure code, mass, speed, elements) after ``burn`` (None: no burn)."""
        if burn is None:
            vel, mass_final, elements = v, float(mass), at_termination
        else:
            vel, mass_final, elements = burn.velocity_I, burn.mass_final, burn.elements
        speed = float(np.linalg.norm(vel))
        f1 = float(fuel_objective(mass_final, float(take_off_mass), float(empty_mass)))
        if lateral:
            f2 = target_orbit_objective_lateral(
                altitude, speed, elements.eccentricity, elements.inclination, elements.raan,
                float(target.altitude), float(target.speed), float(target.inclination), float(target.raan),
                float(target.initial_altitude), float(target.initial_speed),
            )
        else:
            f2 = target_orbit_objective_longitudinal(
                altitude, speed, elements.eccentricity, float(target.altitude), float(target.speed),
                float(target.initial_altitude), float(target.initial_speed),
            )
        code = int(failure_code(int(termination_code), float(maxima[0]), float(maxima[1]), float(maxima[2]),
                                float(limits[0]), float(limits[1]), float(limits[2]), float(mass_final),
                                float(empty_mass), rule == "thesis"))
        f1, f2 = penalised_objectives(f1, float(f2), code != FAIL_NONE)
        # eq 8.2; a run that did not fail has mass left above the empty mass, so its payload is > 0
        payload = 0.0 if code != FAIL_NONE else max(0.0, float(payload_mass(f1, float(take_off_mass),
                                                                             float(empty_mass))))
        return float(f1), float(f2), payload, code, float(mass_final), speed, elements

    burns = {rule_name: None for rule_name in INSERTIONS}
    if termination_code == T.TARGET_ALTITUDE_REACHED:
        burns = {rule_name: circularise(r, v, mass, empty_mass, specific_impulse, mu, g0, rule_name)
                 for rule_name in INSERTIONS}
    outcomes = {rule_name: outcome(burn) for rule_name, burn in burns.items()}
    f1, f2, payload, code, mass_final, speed, elements = outcomes[insertion]
    failed = code != FAIL_NONE
    accuracy = orbit_accuracy(elements, target, mu)
    # the plane change a satellite would make after separation: node and inclination error (lateral); the
    # longitudinal problem aims at the inclination only (its node is not a target)
    theta = accuracy.plane_error if lateral else abs(accuracy.inclination_error)
    exact = 0.0 if failed else float(exact_orbit_payload(payload, mass_final, float(target.speed), theta))
    return AscentObjectives(
        f1,
        f2,
        payload,
        failed,
        mass_final,
        altitude,
        speed,
        elements,
        burns[insertion],
        FAILURE_REASONS[code],
        insertion,
        accuracy,
        exact,
        outcomes["true"][2],
        outcomes["thesis"][2],
        apogee_margin,
    )


__all__ = [
    "CIRCULARISATION_SPECIFIC_IMPULSE",
    "EMPTY_MASS",
    "INITIAL_ALTITUDE",
    "INITIAL_SPEED",
    "PENALTY_OBJECTIVE",
    "TAKE_OFF_MASS",
    "TARGET_ALTITUDE",
    "TARGET_INCLINATION",
    "TARGET_RAAN",
    "TARGET_SPEED",
    "AXIAL_LOAD_LIMIT_G0",
    "DYNAMIC_PRESSURE_LIMIT",
    "FAILURE_REASONS",
    "FAILURE_RULES",
    "HEAT_FLUX_LIMIT",
    "LIMIT_TOLERANCE",
    "THESIS_LIMIT_FACTOR",
    "AscentObjectives",
    "Circularisation",
    "TargetOrbit",
    "ascent_objectives",
    "INSERTIONS",
    "Accuracy",
    "orbit_accuracy",
    "circularise",
    "fuel_objective",
    "inclination_objective",
    "failure_code",
    "is_failed_run",
    "normalised_shortfall",
    "payload_mass",
    "penalised_objectives",
    "raan_objective",
    "target_orbit_objective_lateral",
    "target_orbit_objective_longitudinal",
]
