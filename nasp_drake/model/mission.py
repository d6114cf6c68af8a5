"""The mission, written once: target orbit, launch site and initial state, limits, canard cut-off, masses.

Every module that needs one of these facts reads it from here (SI units and radians; the
thesis tables quoted per field). The description is frozen: a study that changes a fact builds
a new object with :func:`dataclasses.replace`, it does not edit this one.

Masses. The thesis gives two sets: take-off 136,079 kg and empty 59,968 kg (chapter 4, the vehicle
data of section 4.2) and take-off 133,800 kg (Table 8.4) with empty 58,968 kg (Tables 5.3, 5.11,
8.5) in the optimisation of chapter 8. They are the two named presets of :data:`MASS_PRESETS`;
``thesis-ch8`` is the default of every command (the study of chapter 8 is what the toolkit reproduces); the
vehicle's mass table (TM Fig 33) spans [59968, 136079] kg, so below 59,968 kg the c.g. and inertias are held
at the table's end (clamped), which only the last 1,000 kg of a chapter-8 ascent can reach.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .environment.earth import MU_EARTH, R_EARTH_MEAN


@dataclass(frozen=True)
class TargetOrbitFacts:
    """Target orbit of thesis Tables 5.10 / 8.11."""

    altitude_m: float = 120.0e3  # [m] circular orbit altitude above R_EARTH_MEAN
    inclination_rad: float = math.radians(45.0)  # [rad] 45 deg
    raan_rad: float = math.radians(306.0)  # [rad] 306 deg (Table 8.11)

    @property
    def radius_m(self) -> float:
        """Orbit radius [m]."""
        return R_EARTH_MEAN + self.altitude_m

    @property
    def speed_ms(self) -> float:
        """Circular speed sqrt(mu / r) at the target altitude [m/s] (eq 5.21; 7836.3 m/s at 120 km)."""
        return math.sqrt(MU_EARTH / self.radius_m)


@dataclass(frozen=True)
class LaunchSite:
    """Initial state of thesis Tables 5.12 (translational) and 5.13 (rotational), heading excepted.

    The heading follows from the target inclination (eqs 5.15-5.16 or 5.29); the body rates are the
    Earth's (the vehicle is at rest on the rotating Earth).
    """

    altitude_m: float = 0.0  # [m] above R_EARTH_MEAN (Table 5.12: distance R_E)
    longitude_rad: float = math.radians(23.433)  # [rad] Table 5.12
    latitude_rad: float = 0.0  # [rad] geocentric, Table 5.12
    ground_speed_ms: float = 170.0  # [m/s] relative to the rotating Earth, Table 5.12
    flight_path_angle_rad: float = math.radians(5.0)  # [rad] Table 5.12
    angle_of_attack_rad: float = math.radians(5.0)  # [rad] Table 5.13
    sideslip_rad: float = 0.0  # [rad] Table 5.13
    bank_rad: float = 0.0  # [rad] Table 5.13


@dataclass(frozen=True)
class Limits:
    """Termination conditions of Tables 5.11 / 8.5 (the mass limit is the preset's empty mass) and the
    inequality constraints of Table 8.6 that the G&C enforces."""

    altitude_min_m: float = 0.0  # [m] Table 5.11: h < 0 ends the run
    altitude_max_m: float = 120.0e3  # [m] Table 5.11: h > 120 km ends the run (target reached)
    duration_max_s: float = 4000.0  # [s] Table 5.11: t > t0 + 4000 s
    alpha_min_rad: float = math.radians(-2.0)  # [rad] Table 5.11
    alpha_max_rad: float = math.radians(13.0)  # [rad] Table 5.11
    dynamic_pressure_max_pa: float = 95.0e3  # [Pa] Table 8.6
    heat_flux_max_wm2: float = 8.0e6  # [W/m^2] Table 8.6: 8000 kW/m^2
    axial_acceleration_max_g0: float = 1.0  # [g0] Table 8.6


@dataclass(frozen=True)
class MassPreset:
    """Take-off and empty (operating empty) mass of one reading of the thesis."""

    name: str
    take_off_mass_kg: float  # [kg] m_MTOW
    empty_mass_kg: float  # [kg] m_OEW: the termination limit and the circularisation floor
    source: str  # where the thesis gives it


#: the two readings of the thesis (module docstring)
MASS_PRESETS = {
    "thesis-ch4": MassPreset("thesis-ch4", 136079.0, 59968.0, "thesis section 4.2 (vehicle data)"),
    "thesis-ch8": MassPreset("thesis-ch8", 133800.0, 58968.0, "thesis Tables 8.4 (take-off) and 8.5 / 5.11 (empty)"),
}
#: the default of every command and of AscentScenario: the masses of the thesis's chapter-8 optimisation (its
#: Tables 8.15-8.16, the study this toolkit reproduces); thesis-ch4 (section 4.2) on request
DEFAULT_MASS_PRESET = "thesis-ch8"


def mass_preset(name: str = DEFAULT_MASS_PRESET) -> MassPreset:
    """The named preset; an unknown name is a ValueError listing the accepted ones."""
    try:
        return MASS_PRESETS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown mass preset {name!r}; accepted: {', '.join(MASS_PRESETS)}") from None


@dataclass(frozen=True)
class Mission:
    """The whole mission description."""

    target: TargetOrbitFacts = TargetOrbitFacts()
    launch_site: LaunchSite = LaunchSite()
    limits: Limits = Limits()
    #: canard trim and canard aerodynamics below this Mach number, retracted above (TM p. 6; thesis 4.2.1, 6.2.3)
    canard_cutoff_mach: float = 0.9
    masses: MassPreset = field(default_factory=lambda: mass_preset(DEFAULT_MASS_PRESET))

    def to_dict(self) -> dict:
        from dataclasses import asdict
        out = asdict(self)
        out["target"]["speed_ms"] = self.target.speed_ms
        return out


#: the mission of the thesis, default masses
MISSION = Mission()

# flat names for the defaults of other modules (one-line reads)
TARGET_ALTITUDE_M = MISSION.target.altitude_m
TARGET_INCLINATION_RAD = MISSION.target.inclination_rad
TARGET_RAAN_RAD = MISSION.target.raan_rad
TARGET_SPEED_MS = MISSION.target.speed_ms
CANARD_CUTOFF_MACH = MISSION.canard_cutoff_mach
TAKE_OFF_MASS_KG = MISSION.masses.take_off_mass_kg
EMPTY_MASS_KG = MISSION.masses.empty_mass_kg
