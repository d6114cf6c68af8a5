"""Earth constants used throughout nasp_drake (SI units).

Every value states its source. The thesis (de Vries 2022) uses a spherical
Earth of mean radius 6371 km for altitude; its target circular speed of
7836.3 m/s at 120 km (Table 8.11) follows from ``sqrt(MU / (R + 120 km))``
with these values.
"""

#: Gravitational parameter of the Earth [m^3/s^2]. EGM96 / WGS84 value
#: (IERS Conventions 2010, Table 1.1: GM = 3.986004418e14 m^3 s^-2).
MU_EARTH = 3.986004418e14

#: Second zonal harmonic J2 [-] (un-normalised), EGM96: C20 = -4.84165371736e-4
#: normalised, so J2 = -sqrt(5) * C20 = 1.08262668e-3.
J2_EARTH = 1.08262668e-3

#: Reference (equatorial) radius that goes with MU_EARTH and J2_EARTH in the
#: gravity potential [m] (EGM96 / WGS84 semi-major axis).
R_J2_REFERENCE = 6378137.0

#: Mean radius of the spherical Earth used for altitude, latitude and the
#: initial state [m] (thesis section 4.1.1; IUGG mean radius 6371.0 km).
R_EARTH_MEAN = 6371000.0

#: Rotation rate of the Earth about the inertial z-axis [rad/s]
#: (thesis eq 3.22; IERS nominal sidereal rate 7.292115e-5 rad/s).
OMEGA_EARTH = 7.292115e-5

#: Standard gravity [m/s^2] (thesis eq 2.4; CGPM 1901 conventional value).
G0 = 9.80665
