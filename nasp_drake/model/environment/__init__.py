"""Earth environment: US Standard Atmosphere 1976, point-mass + J2 gravity, Earth constants."""

from .atmosphere import US76State, us76
from .earth import G0, J2_EARTH, MU_EARTH, OMEGA_EARTH, R_EARTH_MEAN, R_J2_REFERENCE
from .gravity import gravity_acceleration, gravity_potential

__all__ = [
    "us76", "US76State", "gravity_acceleration", "gravity_potential",
    "MU_EARTH", "J2_EARTH", "R_J2_REFERENCE", "R_EARTH_MEAN", "OMEGA_EARTH", "G0",
]
