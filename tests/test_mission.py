"""One mission description: every module reads the target orbit, limits, masses and canard cut-off from it."""

import dataclasses
import math

import pytest

from nasp_drake.model import mission
from nasp_drake.model.environment.earth import MU_EARTH, R_EARTH_MEAN
from nasp_drake.model.flight_state import InitialConditions, ground_heading_for_inclination
from nasp_drake.model.environment.earth import OMEGA_EARTH
from nasp_drake.outcome import objectives as J
from nasp_drake.gnc.settings import GncSettings
from nasp_drake.gnc.reference import TARGET_CIRCULAR_SPEED, HeadingLaw
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.runner import PlantCheck, scenario_with_masses
from nasp_drake.outcome.termination import (T_ALPHA_MAX, T_ALPHA_MIN, T_ALTITUDE_MAX, T_ALTITUDE_MIN, T_MASS_MIN,
                                            T_TIME_MAX, termination_limits)
from nasp_drake.model.vehicle.aerodynamics import CANARD_MACH_LIMIT

M = mission.MISSION


def test_target_speed_is_the_circular_speed_of_the_target_radius():
    assert M.target.speed_ms == math.sqrt(MU_EARTH / (R_EARTH_MEAN + 120e3))
    assert M.target.speed_ms == pytest.approx(7836.3, abs=0.05)  # Table 8.11 / eq 5.21
    higher = dataclasses.replace(M.target, altitude_m=400e3)
    assert higher.speed_ms == math.sqrt(MU_EARTH / (R_EARTH_MEAN + 400e3))


def test_guidance_objective_and_reference_aim_at_the_same_orbit():
    s, scenario = GncSettings(), AscentScenario()
    assert s.target_inclination == scenario.target.inclination == HeadingLaw().target_inclination \
        == J.TARGET_INCLINATION == M.target.inclination_rad == math.radians(45.0)
    assert s.target_speed == scenario.target.speed == TARGET_CIRCULAR_SPEED == J.TARGET_SPEED == M.target.speed_ms
    assert scenario.target.altitude == J.TARGET_ALTITUDE == M.target.altitude_m
    assert scenario.target.raan == M.target.raan_rad == math.radians(306.0)


def test_a_scenario_whose_objective_and_guidance_disagree_is_refused():
    other = AscentScenario().target._replace(inclination=math.radians(50.0))
    with pytest.raises(ValueError, match="target.inclination .* settings.target_inclination"):
        AscentScenario(target=other)
    both = AscentScenario(target=other, settings=GncSettings(target_inclination=math.radians(50.0)))
    assert both.target.inclination == both.settings.target_inclination


def test_canard_cut_off_is_one_number_for_trim_and_aerodynamics():
    assert GncSettings().canard_mach == CANARD_MACH_LIMIT == M.canard_cutoff_mach == 0.9


def test_limits_of_tables_5_11_and_8_6():
    limits = termination_limits()
    assert limits[T_ALTITUDE_MIN] == M.limits.altitude_min_m == 0.0
    assert limits[T_ALTITUDE_MAX] == M.limits.altitude_max_m == M.target.altitude_m
    assert limits[T_TIME_MAX] == M.limits.duration_max_s == AscentScenario().duration_s == 4000.0
    assert (limits[T_ALPHA_MIN], limits[T_ALPHA_MAX]) == (math.radians(-2.0), math.radians(13.0))
    assert limits[T_MASS_MIN] == M.masses.empty_mass_kg
    s = GncSettings()
    assert (s.dynamic_pressure_limit, s.heat_flux_limit) == (95e3, 8e6) == (M.limits.dynamic_pressure_max_pa,
                                                                            M.limits.heat_flux_max_wm2)


def test_launch_site_and_heading_of_tables_5_12_and_5_13():
    c, site = InitialConditions(), M.launch_site
    assert (c.altitude, c.longitude, c.latitude, c.ground_speed) == (0.0, math.radians(23.433), 0.0, 170.0)
    assert (c.flight_path_angle, c.angle_of_attack, c.sideslip, c.bank) == (
        site.flight_path_angle_rad, site.angle_of_attack_rad, 0.0, 0.0) == (math.radians(5), math.radians(5), 0, 0)
    expected = ground_heading_for_inclination(M.target.inclination_rad, 0.0, M.target.speed_ms,
                                              OMEGA_EARTH * R_EARTH_MEAN)
    assert c.heading == expected and math.degrees(c.heading) == pytest.approx(42.49, abs=0.01)


@pytest.mark.parametrize("name,take_off,empty", [("thesis-ch4", 136079.0, 59968.0), ("thesis-ch8", 133800.0, 58968.0)])
def test_mass_presets_of_the_thesis(name, take_off, empty):
    preset = mission.mass_preset(name)
    assert (preset.take_off_mass_kg, preset.empty_mass_kg) == (take_off, empty)
    scenario = scenario_with_masses(name)
    assert (scenario.take_off_mass_kg, scenario.empty_mass_kg) == (take_off, empty)
    assert scenario.limits()[T_MASS_MIN] == empty


def test_default_masses_are_the_default_preset_everywhere():
    default = mission.mass_preset(mission.DEFAULT_MASS_PRESET)
    scenario, check = AscentScenario(), PlantCheck("coast", duration_s=1.0)
    assert (scenario.take_off_mass_kg, scenario.empty_mass_kg) == (default.take_off_mass_kg, default.empty_mass_kg)
    assert (J.TAKE_OFF_MASS, J.EMPTY_MASS) == (default.take_off_mass_kg, default.empty_mass_kg)
    assert (check.take_off_mass_kg, check.empty_mass_kg) == (default.take_off_mass_kg, default.empty_mass_kg)


def test_unknown_preset_and_impossible_masses_are_refused():
    with pytest.raises(ValueError, match="unknown mass preset 'heavy'; accepted: thesis-ch4, thesis-ch8"):
        mission.mass_preset("heavy")
    with pytest.raises(ValueError, match="0 < empty"):
        AscentScenario(take_off_mass_kg=50000.0)


def test_the_mission_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        M.target.altitude_m = 100e3
    with pytest.raises(dataclasses.FrozenInstanceError):
        M.masses.take_off_mass_kg = 1.0
