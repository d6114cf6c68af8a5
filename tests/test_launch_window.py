"""Node change of a satellite in orbit (thesis eqs 8.9-8.10, Fig 8.26) on hand-worked numbers."""

import math

import pytest

from nasp_drake.model import node_change as W
from nasp_drake.model.environment.earth import G0


def test_node_shift_is_the_earth_rotation():
    assert math.degrees(W.node_shift_for_launch_time(3600.0)) == pytest.approx(15.041, abs=1e-3)
    assert W.node_shift_for_launch_time(-7200.0) == pytest.approx(-2 * W.node_shift_for_launch_time(3600.0))
    with pytest.raises(ValueError, match="finite"):
        W.node_shift_for_launch_time(float("nan"))


def test_eq_8_9_on_hand_worked_cases():
    # a polar orbit turned by 180 deg reverses its velocity: 2 V
    assert W.node_change_delta_v(7800.0, math.pi / 2, math.pi) == pytest.approx(15600.0)
    # an equatorial orbit has no node to turn
    assert W.node_change_delta_v(7800.0, 0.0, 0.5) == pytest.approx(0.0, abs=1e-12)
    # 45 deg, 30 deg: 2 V sin45 sin15
    assert W.node_change_delta_v(7836.0, math.radians(45), math.radians(30)) == pytest.approx(
        2 * 7836.0 * math.sin(math.radians(45)) * math.sin(math.radians(15)))
    assert W.node_change_delta_v(7836.0, math.radians(45), -0.3) == W.node_change_delta_v(7836.0, math.radians(45), 0.3)


def test_eq_8_10_is_the_rocket_equation():
    m0, dv, isp = 5100.0, 2868.0, 300.0
    mp = W.propellant_for_delta_v(m0, dv, isp)
    # the remaining mass obeys Tsiolkovsky: dv = Isp g0 ln(m0 / mf)
    assert isp * G0 * math.log(m0 / (m0 - mp)) == pytest.approx(dv, rel=1e-12)
    assert W.propellant_for_delta_v(m0, 0.0, isp) == 0.0
    with pytest.raises(ValueError, match="specific impulse"):
        W.propellant_for_delta_v(m0, dv, 0.0)


def test_two_hour_window_costs_a_satellite_about_half_its_mass():
    s = W.satellite_node_change(7200.0)
    assert s["node_shift_deg"] == pytest.approx(30.08, abs=0.01)
    v = W.circular_speed(120e3)
    assert v == pytest.approx(7836.0, abs=2.0)
    assert s["satellite_delta_v_ms"] == pytest.approx(2 * v * math.sin(math.radians(45)) * math.sin(math.radians(15.04)), rel=1e-4)
    assert 0.4 * 5100 < s["satellite_propellant_isp450_kg"] < s["satellite_propellant_isp300_kg"] < 5100
