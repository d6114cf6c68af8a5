"""The robust pitch-loop laws of gnc.robust (issue 12) on hand-worked inputs, and the law switch."""

import dataclasses
import math

import numpy as np
import pytest

from nasp_drake.gnc.decision import nominal_decision
from nasp_drake.gnc import layout as C
from nasp_drake.gnc.settings import GncSettings
from nasp_drake.gnc.guidance import alpha_indi
from nasp_drake.gnc.guidance import bank_ndi
from nasp_drake.gnc.reference import ground_heading_for_inclination_cos_i
from nasp_drake.gnc.robust import (ground_heading_on_branch, hedged_flight_path_rate, hedged_side_force,
                                   lift_bank_limit, limited_alpha_command, limited_bank_command,
                                   natural_pitch_moment_slope, near_latitude_vertex, q_scheduled_gain,
                                   saturation_hedged_alpha, neutral_surface)

DEG = math.pi / 180


def test_hedge_removes_exactly_the_surface_lift_from_the_flight_path_rate():
    # 1e5 kg at 2000 m/s, 4e5 N of elevon lift, wings level: 4e5 / (1e5 * 2000) = 2e-3 rad/s
    assert hedged_flight_path_rate(0.01, 4.0e5, 1.0e5, 2000.0, 0.0) == pytest.approx(0.008)
    # banked 60 deg: only half of that lift acts in the vertical plane
    assert hedged_flight_path_rate(0.01, 4.0e5, 1.0e5, 2000.0, 60 * DEG) == pytest.approx(0.009)
    # no surface lift: the thesis's gammadot0
    assert hedged_flight_path_rate(0.01, 0.0, 1.0e5, 2000.0, 0.3) == 0.01


def test_hedged_alpha_command_no_longer_answers_an_elevon_lift_change():
    # linear lift: gammadot = gdot_rest + (q S CL_a alpha + L_el) / (m V); the hedged command is the same
    # whatever the elevon lift, the thesis command moves by -L_el / (q S CL_a)
    q, s, cla, m, v = 30e3, 334.73, 2.0, 1.0e5, 2500.0
    alpha, nu = 2 * DEG, 0.001
    cmds, thesis = [], []
    for lift_el in (0.0, 2.0e5, -2.0e5):
        gdot0 = -0.002 + (q * s * cla * alpha + lift_el) / (m * v)
        cmds.append(alpha_indi(alpha, nu, hedged_flight_path_rate(gdot0, lift_el, m, v, 0.0), cla, q, s, m, v, 0.0,
                               -DEG, 12 * DEG))
        thesis.append(alpha_indi(alpha, nu, gdot0, cla, q, s, m, v, 0.0, -DEG, 12 * DEG))
    assert cmds[1] == pytest.approx(cmds[0], abs=1e-15) and cmds[2] == pytest.approx(cmds[0], abs=1e-15)
    assert thesis[0] - thesis[1] == pytest.approx(2.0e5 / (q * s * cla))


def test_alpha_gain_scheduled_on_dynamic_pressure():
    assert q_scheduled_gain(2.0, 80e3, 40e3, 0.25) == 2.0  # above q_ref: full gain
    assert q_scheduled_gain(2.0, 20e3, 40e3, 0.25) == pytest.approx(1.0)  # half the reference q
    assert q_scheduled_gain(2.0, 1e3, 40e3, 0.25) == pytest.approx(0.5)  # floored
    assert q_scheduled_gain(2.0, 1e3, 0.0, 0.25) == 2.0  # scheduling off


def test_alpha_reference_limiter():
    assert limited_alpha_command(1 * DEG, 4 * DEG, 0.5 * DEG) == pytest.approx(1.5 * DEG)
    assert limited_alpha_command(1 * DEG, -1 * DEG, 0.5 * DEG) == pytest.approx(0.5 * DEG)
    assert limited_alpha_command(1 * DEG, 1.2 * DEG, 0.5 * DEG) == pytest.approx(1.2 * DEG)


def test_saturation_hedge_holds_only_the_direction_that_grows_the_untrimmed_moment():
    lim, margin, el, spent = 25 * DEG, 0.5 * DEG, -15 * DEG, 12 * DEG
    # TVC at +limit (no nose-down moment left) and elevons spent, statically unstable airframe (alpha up =
    # nose up): no alpha up
    assert saturation_hedged_alpha(2 * DEG, 3 * DEG, 25 * DEG, lim, margin, 1.0, el, spent) == 2 * DEG
    assert saturation_hedged_alpha(2 * DEG, 1 * DEG, 25 * DEG, lim, margin, 1.0, el, spent) == 1 * DEG
    # the elevons still have authority: nothing held
    assert saturation_hedged_alpha(2 * DEG, 3 * DEG, 25 * DEG, lim, margin, 1.0, -5 * DEG, spent) == 3 * DEG
    # stable airframe: alpha down would add nose-up moment
    assert saturation_hedged_alpha(2 * DEG, 1 * DEG, 24.7 * DEG, lim, margin, -1.0, el, spent) == 2 * DEG
    assert saturation_hedged_alpha(2 * DEG, 3 * DEG, 24.7 * DEG, lim, margin, -1.0, el, spent) == 3 * DEG
    # at -limit the opposite, and away from the limit nothing is held
    assert saturation_hedged_alpha(2 * DEG, 1 * DEG, -25 * DEG, lim, margin, 1.0, el, spent) == 2 * DEG
    assert saturation_hedged_alpha(2 * DEG, 3 * DEG, 10 * DEG, lim, margin, 1.0, el, spent) == 3 * DEG


def test_surfaces_return_to_neutral_at_the_rate_limit():
    assert neutral_surface(-9 * DEG, 4 * DEG) == pytest.approx(-5 * DEG)
    assert neutral_surface(3 * DEG, 4 * DEG) == 0.0
    assert neutral_surface(0.0, 4 * DEG) == 0.0


def test_natural_pitch_moment_slope():
    # Cm from 0.010 to 0.012 over 0.5 deg, c = 24.38 m, x_cg = 0.5 m, CL_alpha = 1.5 at alpha = 0
    slope = natural_pitch_moment_slope(0.012, 0.010, 0.25 * DEG, 1.5, 0.0, 0.5, 24.38)
    assert slope == pytest.approx(24.38 * 0.002 / (0.5 * DEG) + 0.75)


def test_control_law_is_one_setting_packed_into_the_gnc_vector():
    robust = nominal_decision().gnc(GncSettings())
    thesis = nominal_decision().gnc(dataclasses.replace(GncSettings(), control_law="thesis"))
    assert robust[C.G_CONTROL_LAW] == C.LAW_ROBUST and thesis[C.G_CONTROL_LAW] == C.LAW_THESIS
    assert np.array_equal(np.delete(robust, C.G_CONTROL_LAW), np.delete(thesis, C.G_CONTROL_LAW))
    with pytest.raises(ValueError, match="control_law must be one of thesis, robust"):
        GncSettings(control_law="fast")


def test_trim_allocation_minimises_cosine_loss_plus_trim_drag():
    from nasp_drake.gnc.trim import allocated_elevon_trim_moment

    T, l, q, s, c, cmd, k = 2.0e6, 10.0, 30e3, 334.73, 24.38, -0.5, 0.05
    moment = 1.0e6
    m_e = allocated_elevon_trim_moment(moment, T, l, q, s, c, cmd, k, 1.0)
    # hand-worked: a = 1/(2 T l^2) = 2.5e-9, b = k / (q S c^2 Cmd^2) = 0.05 / (30e3 * 334.73 * 594.38 * 0.25)
    a, b = 2.5e-9, 0.05 / (30e3 * 334.73 * 24.38 ** 2 * 0.25)
    assert m_e == pytest.approx(moment * a / (a + b))

    # it is the minimum of the second-order cost over the split
    def cost(me):
        return (moment - me) ** 2 * a + me ** 2 * b
    assert cost(m_e) < cost(0.98 * m_e) and cost(m_e) < cost(1.02 * m_e) and cost(m_e) < cost(0.0)
    # the elevons' trim deflection is capped: |M_e| <= q S c |Cm_delta| delta_max
    assert m_e < q * s * c * 0.5 * 0.5 * DEG  # (uncapped at 0.5 deg)
    capped = allocated_elevon_trim_moment(moment, T, l, q, s, c, cmd, k, 0.2 * DEG)
    assert capped == pytest.approx(q * s * c * 0.5 * 0.2 * DEG)
    # engine off or no dynamic pressure: all to the thrust vector (the thesis)
    assert allocated_elevon_trim_moment(moment, 0.0, l, q, s, c, cmd, k, 1.0) == 0.0
    assert allocated_elevon_trim_moment(moment, T, l, 0.0, s, c, cmd, k, 1.0) == 0.0


def test_optimiser_takes_the_control_law_and_the_masses():
    from nasp_drake.campaign.optimizer import OptimizeError, config_from_args, run_masses, validate_config
    from nasp_drake.optimize import _parse

    small = ["--population", "8", "--generations", "1"]
    parser, args = _parse(["--out", "x", "--control-law", "thesis", "--take-off-mass-kg", "133800",
                           "--empty-mass-kg", "58968", *small])
    config, _ = config_from_args(parser, args)
    assert (config.control_law, config.take_off_mass_kg, config.empty_mass_kg) == ("thesis", 133800.0, 58968.0)
    # the default masses are chapter 8's preset; the chapter-4 one is named
    parser, args = _parse(["--out", "x", *small])
    assert run_masses(config_from_args(parser, args)[0]) == (133800.0, 58968.0)
    parser, args = _parse(["--out", "x", "--mass-preset", "thesis-ch4", *small])
    assert run_masses(config_from_args(parser, args)[0]) == (136079.0, 59968.0)
    for bad in (["--take-off-mass-kg", "50000"], ["--mass-preset", "thesis-ch9"], ["--duration", "0"]):
        parser, args = _parse(["--out", "x", *bad, *small])
        with pytest.raises(OptimizeError, match="mass|preset|duration"):
            validate_config(config_from_args(parser, args)[0])


def test_side_force_hedge_keeps_the_rudder_side_force_out_of_the_bank_command():
    # wings level, on heading (nu_chi = 0), gamma = 0 at the equator: horizontal = -side, vertical = m (g - V^2/r)
    m, v, r, g = 1.0e5, 2000.0, 6.4e6, 9.8
    vertical = m * (g - v * v / r)  # 9.175e5 N
    assert hedged_side_force(3.0e4, 1.0e4) == 2.0e4
    # 1e5 N of rudder side force: the thesis law banks by atan(1e5 / 9.175e5) = 6.22 deg
    thesis = bank_ndi(1.0e6, 1.0e5, 0.0, m, v, 0.0, 0.0, r, 0.0, g, 0.0, 0.0, 0.01)
    assert thesis == pytest.approx(-math.atan(1.0e5 / vertical))
    assert math.degrees(abs(thesis)) == pytest.approx(6.22, abs=0.01)
    # hedged: only the airframe's side force (here 2e4 N from sideslip) is left, whatever the rudder adds
    for rudder_side in (0.0, 1.0e5, -1.0e5):
        hedged = bank_ndi(1.0e6, hedged_side_force(2.0e4 + rudder_side, rudder_side), 0.0, m, v, 0.0, 0.0, r, 0.0, g,
                          0.0, 0.0, 0.01)
        assert hedged == pytest.approx(-math.atan(2.0e4 / vertical), abs=1e-15)


def test_bank_command_limited_in_magnitude_and_step():
    assert limited_bank_command(10 * DEG, 60 * DEG, 45 * DEG, 1 * DEG) == pytest.approx(11 * DEG)
    assert limited_bank_command(50 * DEG, 60 * DEG, 45 * DEG, 1 * DEG) == pytest.approx(49 * DEG)  # back to the limit
    assert limited_bank_command(0.0, -0.5 * DEG, 45 * DEG, 1 * DEG) == pytest.approx(-0.5 * DEG)  # small: unchanged
    assert limited_bank_command(-3 * DEG, 20 * DEG, 0.0, 1 * DEG) == pytest.approx(-2 * DEG)  # limit 0: towards level


def test_vertex_hand_over_only_where_the_heading_law_is_ill_conditioned_in_latitude():
    # at the launch latitude (equator) chi_I = 90 deg - i exactly: well conditioned for any inclination, even a
    # small one that the thesis guard (inertial heading within 10 deg of east) hands over
    assert not near_latitude_vertex(5 * DEG, 0.0, 5.5)
    assert math.cos(5 * DEG) / math.cos(0.0) > math.cos(10 * DEG)
    # i = 45 deg at 44.5 deg latitude: ratio cos45/cos44.5 = 0.99139, tan(chi_I) = 7.570, tan(44.5) = 0.9827:
    # d chi_I / d lat = 7.44 > 5.5
    assert near_latitude_vertex(45 * DEG, 44.5 * DEG, 5.5)
    assert not near_latitude_vertex(45 * DEG, 44.5 * DEG, 7.5)
    # 40 deg: 0.8391 * 0.92307 / 0.38463 = 2.01
    assert not near_latitude_vertex(45 * DEG, 40 * DEG, 5.5)
    assert near_latitude_vertex(45 * DEG, 40 * DEG, 2.0)
    # past the vertex (no solution): hand over
    assert near_latitude_vertex(45 * DEG, 46 * DEG, 5.5)


def test_heading_reference_on_the_flown_branch():
    # no Earth rotation: chi = chi_I = asin(cos 45 / cos 30) = 54.74 deg northbound, 125.26 deg southbound
    north = ground_heading_on_branch(45 * DEG, 30 * DEG, False, 7800.0, 0.0)
    south = ground_heading_on_branch(45 * DEG, 30 * DEG, True, 7800.0, 0.0)
    assert math.degrees(north) == pytest.approx(54.7356, abs=1e-3)
    assert math.degrees(south) == pytest.approx(125.2644, abs=1e-3)
    # the two branches meet at the vertex: no step when the vehicle passes it
    assert ground_heading_on_branch(45 * DEG, 45 * DEG - 1e-9, True, 7800.0, 0.0) == pytest.approx(
        ground_heading_on_branch(45 * DEG, 45 * DEG - 1e-9, False, 7800.0, 0.0), abs=1e-4)
    # northbound it is the thesis reference (eqs 5.24-5.25), Earth rotation included
    for lat in (0.0, 10 * DEG, 30 * DEG):
        assert ground_heading_on_branch(45 * DEG, lat, False, 7800.0, 465.1) == \
            ground_heading_for_inclination_cos_i(45 * DEG, lat, 7800.0, 465.1)


def test_bank_limited_to_what_the_lift_margin_can_carry():
    # 1e6 N of lift wings level, dL/dalpha = 1e7 N/rad, alpha 2 deg, usable alpha 10 deg:
    # most lift 1e6 + 1e7 * 8 deg = 2.3963e6 N, cos(sigma_max) = 1e6 / 2.3963e6 = 0.41731: 65.33 deg
    assert math.degrees(lift_bank_limit(0.0, 1.0e6, 1.0e7, 2 * DEG, 10 * DEG, 80 * DEG)) == pytest.approx(65.33, abs=0.01)
    assert lift_bank_limit(0.0, 1.0e6, 1.0e7, 2 * DEG, 10 * DEG, 45 * DEG) == 45 * DEG
    # no more alpha (pitch trim spent): the bank may not grow beyond its current 10 deg
    assert lift_bank_limit(10 * DEG, 1.0e6, 1.0e7, 2 * DEG, 2 * DEG, 45 * DEG) == pytest.approx(10 * DEG)
    # no positive vertical lift: only the fixed limit
    assert lift_bank_limit(0.0, -1.0e5, 1.0e7, -1 * DEG, 10 * DEG, 45 * DEG) == 45 * DEG


@pytest.fixture(scope="module")
def vehicle():
    from nasp_drake.model.vehicle.data import load_vehicle
    return load_vehicle()


def _ct(bundle, mach, q, phi):
    from nasp_drake.model.vehicle import bundle as V
    return V.engine_value(bundle, V.new_aero_point(), V.EN_CT, mach, q, phi)


@pytest.mark.parametrize("mach, q", [(10.0, 94228.3), (9.4, 94870.0), (6.3, 52000.0), (15.0, 30000.0)])
def test_throttle_inversion_walks_the_engine_table_across_the_stoichiometric_kink(vehicle, mach, q):
    """Robust law 15: the equivalence ratio whose C_T is C_T(phi0) + dC_T, exact for the piecewise-linear phi
    axis of the table; the local-slope step of eq 6.19a overshoots the kink at phi = 1 by the slope ratio."""
    from nasp_drake.model.vehicle import bundle as V
    b = vehicle.bundle
    point = V.new_aero_point()
    for phi0 in (1.14, 0.9, 0.3, 1.6):
        ct0 = _ct(b, mach, q, phi0)
        for dct in (-0.5, -1.5, -4.0, 0.2, 1.0, 3.0):
            phi = V.engine_phi_for_ct(b, point, mach, q, phi0, dct, 2.5)
            assert 0.0 <= phi <= 2.5
            if 0.0 < phi < 2.5:  # reachable: C_T there is the target, to rounding
                assert _ct(b, mach, q, phi) == pytest.approx(ct0 + dct, abs=1e-9)
            elif phi == 0.0:
                assert ct0 + dct <= _ct(b, mach, q, 0.0) + 1e-12
            else:
                assert ct0 + dct >= _ct(b, mach, q, 2.5) - 1e-12
    # the hand-worked kink at Mach 10 (a grid Mach and q): C_T 10.655 at phi = 1, 12.459 at 1.99 (slope 1.82),
    # 7.580 at 0.71 (slope 10.66 down to 0.98 and 1.00); from 1.14 a cut of 1.0 m^2 lands below the kink
    if (mach, q) == (10.0, 94228.3):
        phi = V.engine_phi_for_ct(b, point, mach, q, 1.14, -1.0, 2.5)
        slope_above = (_ct(b, mach, q, 1.14) - _ct(b, mach, q, 1.0)) / 0.14
        local_step = 1.14 - 1.0 / slope_above  # what the local slope would have commanded
        assert 0.9 < phi < 1.0 and local_step < 0.7
    assert V.engine_phi_for_ct(b, point, mach, q, 1.2, 0.0, 2.5) == 1.2


@pytest.mark.slow
@pytest.mark.parametrize("t0", [0, -1800])
def test_the_throttle_does_not_chatter_where_the_speed_limit_takes_over(vehicle, t0):
    """The committed t0 = 0 and -1800 s selections meet their dynamic-pressure speed limit near Mach 9.4 with
    phi = 1.14, above the stoichiometric kink. With the local-slope step of eq 6.19a the equivalence ratio
    alternated (0.30 / 1.06 / 0.43 / 1.03 ... with the thrust vector between 7.5 and 11.5 deg) for 6 and 18
    updates; robust law 15 leaves the limit without one reversal of more than 0.1 in the whole ascent."""
    import json
    from pathlib import Path

    import pandas as pd

    from nasp_drake.gnc.decision import Decision
    from nasp_drake.simulation.evaluate import evaluate
    from nasp_drake.simulation.scenario import AscentScenario

    root = Path(__file__).resolve().parent / "data" / "launch_window_2e152c0"  # the selections of commit 2e152c0
    meta = json.loads((root / f"run_t0_{t0}s.json").read_text())
    row = pd.read_csv(root / "selected.csv").query("launch_time_s == @t0").iloc[0]
    decision = Decision.from_vector(row[meta["decision_names"]].to_numpy(float), lateral=True)
    result = evaluate(decision, AscentScenario.from_record(meta["scenario"]), vehicle, trajectory=True, log_every=1)
    assert result.termination_reason == "target_altitude_reached"
    d = np.diff(result.trajectory["equivalence_ratio"].to_numpy())
    reversals = (d[1:] * d[:-1] < 0) & (np.abs(d[1:]) > 0.1) & (np.abs(d[:-1]) > 0.1)
    assert reversals.sum() == 0, result.trajectory["t_s"].to_numpy()[1:-1][reversals][:10]
