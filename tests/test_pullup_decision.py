"""Robust law 14, the computed minimum pull-up speed (gnc.robust, GncSettings.pull_up_rule = "energy")."""

import dataclasses
import math

import numpy as np
import pytest

from nasp_drake.gnc import layout as C
from nasp_drake.gnc import robust as RB
from nasp_drake.gnc.chain import phase_for
from nasp_drake.gnc.decision import Decision
from nasp_drake.gnc.settings import GncSettings, pack
from nasp_drake.model.mission import TARGET_SPEED_MS

MU = 3.986004418e14  # [m^3/s^2]
R = 6371.0e3  # [m] mean sphere
R_T = R + 120.0e3


def test_level_kepler_requirement_is_the_perigee_speed():
    """No lift, level (gamma = 0) at 50 km: the ellipse with perigee r = 6421 km and apogee r_t = 6491 km.

    V^2 = 2 mu r_t / (r (r + r_t)) = 2 * 3.986004418e14 * 6.491e6 / (6.421e6 * 12.912e6) = 6.2414e7 m^2/s^2,
    V = 7900.3 m/s (the 7.90 km/s of robust law 7's docstring).
    """
    r = R + 50.0e3
    assert RB.minimum_pull_up_speed(r, R_T, MU, 0.0, 0.0) == pytest.approx(7900.26, abs=0.05)
    assert RB.minimum_pull_up_speed(r, R_T, MU, 0.0, 0.0) == pytest.approx(
        math.sqrt(2.0 * MU * R_T / (r * (r + R_T))), rel=1e-12)


def test_climb_angle_lowers_the_requirement():
    """gamma = 3 deg at 50 km, no lift: rho^2 = (6421/6491)^2 = 0.978548, cos^2(3 deg) = 0.997261,
    1 - rho^2 cos^2 = 0.024132; 2 mu (1/r - 1/r_t) = 2 * 3.986004418e14 * 1.67953e-9 = 1.33893e6;
    V^2 = 5.5484e7, V = 7448.7 m/s (450 m/s below the level requirement)."""
    r = R + 50.0e3
    assert RB.minimum_pull_up_speed(r, R_T, MU, math.radians(3.0), 0.0) == pytest.approx(7448.7, abs=1.0)


def test_lift_impulse_by_hand():
    """q = 35 kPa, S = 334.73 m^2, alpha_pu = 2.62 deg, T = 270.65 K, g = 9.65 m/s^2, m = 65,690 kg (a traced
    pull-up at 48 km): CL = 0.45989 (0.045728 - 0.001087) = 0.020530, H = 287.05 * 270.65 / 9.65 = 8050.8 m,
    2 Lambda = 2 * 35e3 * 334.73 * 0.020530 * 8050.8 / 65690 = 5.8955e4 m^2/s^2; at 48 km level
    V_min^2 = (1.377594e6 - 0.977938 * 5.8955e4) / (1 - 0.977938) = 5.9831e7, V_min = 7735.0 m/s, 167 m/s below the
    lift-free sqrt(1.377594e6 / 0.022062) = 7902.1 m/s."""
    impulse = RB.pull_up_lift_impulse(35.0e3, 334.73, math.radians(2.62), 270.65, 9.65, 65690.0)
    assert impulse == pytest.approx(5.8955e4, rel=2e-3)
    r = R + 48.0e3
    assert RB.minimum_pull_up_speed(r, R_T, MU, 0.0, impulse) == pytest.approx(7735.0, abs=3.0)
    assert RB.minimum_pull_up_speed(r, R_T, MU, 0.0, 0.0) == pytest.approx(7902.1, abs=1.0)
    assert RB.pull_up_lift_impulse(35.0e3, 334.73, 0.0, 270.65, 9.65, 65690.0) == 0.0  # below zero lift


def test_requirement_falls_with_altitude_and_climb_angle():
    altitudes = np.linspace(30.0e3, 119.0e3, 60)
    for gamma_deg in (0.0, 1.0, 3.0):
        v = [RB.minimum_pull_up_speed(R + h, R_T, MU, math.radians(gamma_deg), 0.0) for h in altitudes]
        assert np.all(np.diff(v) < 0.0)
    v_gamma = [RB.minimum_pull_up_speed(R + 50.0e3, R_T, MU, math.radians(g), 0.0) for g in np.linspace(0, 10, 21)]
    assert np.all(np.diff(v_gamma) < 0.0)
    assert RB.minimum_pull_up_speed(R_T, R_T, MU, 0.0, 0.0) == 0.0


def test_target_radius_from_the_target_speed():
    """The kernel reads r_t = mu / V_circ^2 from the packed target speed: 120 km above the mean sphere."""
    assert MU / TARGET_SPEED_MS ** 2 == pytest.approx(R_T, abs=50.0)


def test_progress_check():
    # 1000 m/s short, closing at 1 m/s^2 (100 m/s in 100 s): 1000 s needed, 1500 s left -> keep going
    assert not RB.cannot_reach_pull_up(1000.0, 1100.0, 100.0, 2500.0, 4000.0)
    # the same with 900 s left, or a deficit that grows -> out of reach
    assert RB.cannot_reach_pull_up(1000.0, 1100.0, 100.0, 3100.0, 4000.0)
    assert RB.cannot_reach_pull_up(1000.0, 990.0, 100.0, 500.0, 4000.0)
    assert not RB.cannot_reach_pull_up(-1.0, 5.0, 100.0, 3900.0, 4000.0)


def test_default_is_the_constant_speed_gate():
    s = GncSettings()
    assert s.pull_up_rule == "speed_gate" and s.pull_up_speed_min == 7650.0
    g = pack(s, np.zeros(6), np.full(3, math.radians(2.0)), 50.0e3, 70.0e3, 1.2)
    assert g[C.G_PULL_UP_RULE] == C.RULE_SPEED_GATE
    assert phase_for(C.PHASE_ASCENT, 51.0e3, g, 7649.9) == C.PHASE_ASCENT
    assert phase_for(C.PHASE_ASCENT, 51.0e3, g, 7650.0) == C.PHASE_PULL_UP
    assert phase_for(C.PHASE_ASCENT, 49.0e3, g, 9000.0) == C.PHASE_ASCENT
    with pytest.raises(ValueError):
        GncSettings(pull_up_rule="never")
    with pytest.raises(ValueError):
        GncSettings(pull_up_rule="energy", control_law="thesis")


#: point 6 of ``python -m nasp_drake.measure.pullup_sample --seed 23`` (rounded): it creeps along the heat-flux limit
#: at 48-52 km below its pull-up altitude (53.8 km) at up to 8.3 km/s until the propellant is gone
CREEPING = dict(gamma_1_deg=20.997, gamma_2_deg=26.099, gamma_3_deg=2.371, gamma_4_deg=0.327, gamma_5_deg=0.118,
                gamma_6_deg=0.012, alpha_1_deg=2.233, alpha_2_deg=3.384, alpha_3_deg=2.286,
                pull_up_altitude_km=53.834, cutoff_altitude_km=73.185, max_equivalence_ratio=0.941,
                delta_i0_deg=-20.009, steepness=4.805, x_half=0.805)


def test_energy_rule_pulls_up_where_the_gate_cruises():
    from nasp_drake.simulation.evaluate import evaluate_many
    from nasp_drake.simulation.scenario import AscentScenario
    from nasp_drake.model.vehicle.data import cached_vehicle
    from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR

    decision = Decision(**CREEPING, lateral=True)
    gate = AscentScenario()
    energy = dataclasses.replace(gate, settings=dataclasses.replace(gate.settings, pull_up_rule="energy"))
    old, new = evaluate_many([(decision, gate), (decision, energy)], cached_vehicle(DEFAULT_TABLE_DIR))
    assert old.termination_reason == "mass_below_empty"
    assert new.termination_reason == "target_altitude_reached"
    assert new.time_s < old.time_s
