"""US Standard Atmosphere 1976 (NOAA-S/T 76-1562, NASA TM-X-74335), -5 km to 1000 km geometric altitude.

Everything is SI: geometric altitude Z [m], temperature [K], pressure [Pa],
density [kg/m^3], speed of sound [m/s], mean molecular weight [kg/kmol]. Equation and
table numbers are those of the standard's Part 1; each formula is also written out.

Below 86 km (standard part 1.2)
-------------------------------
Geopotential H = r0 Z / (r0 + Z) with r0 = 6356.766 km. Seven layers
(Table 4) with bases H_b = 0, 11, 20, 32, 47, 51, 71 km' and molecular-scale
temperature gradients L_b = -6.5, 0, 1, 2.8, 0, -2.8, -2.0 K/km', top 84.852 km'
(= 86 km geometric); T_M0 = 288.15 K, P0 = 101325 Pa. Molecular-scale temperature
T_M = T_Mb + L_b (H - H_b) (eq 23); pressure P = P_b (T_Mb / T_M)^(g0' M0 / (R* L_b))
(eq 33a) or P_b exp(-g0' M0 (H - H_b) / (R* T_Mb)) where L_b = 0 (eq 33b), the base
values chained from the sea level. Kinetic temperature T = T_M M / M0 (eq 22) with
M / M0 from Table 8 (1 below 80 km, linear between its 0.5 km entries from 80 to
86 km); density rho = P M0 / (R* T_M) (eq 42); speed of sound
C_s = (gamma R* T_M / M0)^(1/2) (eq 50), gamma = 1.4.

Above 86 km (standard part 1.3)
-------------------------------
T(Z) in closed form: 186.8673 K to 91 km (eq 25); elliptical
T = Tc + A (1 - ((Z - 91 km) / a)^2)^(1/2) to 110 km, Tc = 263.1905 K, A = -76.3232 K,
a = -19.9429 km (eq 27); 240 K + 12 K/km (Z - 110 km) to 120 km (eq 29);
T = T_inf - (T_inf - T10) exp(-lambda xi), xi = (Z - 120 km)(r0 + 120 km) / (r0 + Z),
T_inf = 1000 K, T10 = 360 K, lambda = 0.01875 /km (eq 31) to 1000 km.
Pressure P = N k T and density rho = sum n_i M_i / N_A come from the number densities
n_i of N2, O, O2, Ar, He and H, which the standard defines by diffusion equations
(section 1.3, eqs 36-40, Tables 6 and 7) integrated from their 86 km values (H from
its 500 km value); k = 1.380622e-23 J/K, N_A = 6.022169e26 /kmol.
:mod:`nasp_drake.model.environment._us76_upper` integrates them once (DOP853, rtol 1e-12;
its docstring gives every formula) and writes ln P, ln rho and their altitude
derivatives on a 100 m grid to ``nasp_drake/data/us76_upper.npz``; here they are
cubic-Hermite interpolated while T is evaluated exactly. Interpolation error: below
3e-9 relative, except in the 100 m below 110 km (5e-7 in rho: the standard's
elliptical segment ends at 239.99973 K, the linear one starts at 240 K) and below
150 km (4e-6: the H step, below). The standard tabulates no speed of sound above 86 km;
this module defines it as C_s = (gamma R* T / M)^(1/2), gamma = 1.4, with the local
mean molecular weight M = sum n_i M_i / sum n_i (continuous with eq 50 at 86 km,
where T / M = T_M / M0).

The standard has no H below 150 km: P and rho step up by 7e-6 and 3e-7 (relative)
there. Every other join is continuous to 1e-9 except 110 km (T: 1.1e-6, above) and
86 km, where the two parts of the standard differ by 1.1e-5 in P, 8e-6 in rho, 5e-7
in T and 2e-7 in C_s (the 86 km number densities and T7 are rounded to 5-7 digits).

Accuracy against the published tables
-------------------------------------
Relative error (model / table - 1) against the values of the standard's Table I
(geometric altitude) and Table 4 (layer bases H_b, as geometric altitudes) held in
``tests/test_atmosphere.py``. The printed values have 5 or 6 significant digits
(rho above 86 km: 4), so errors up to about 5e-5 (5e-4 for rho above 86 km) are the
table's rounding; below 86 km every value rounds to the printed one. n/a: no value
used (none published for C_s above 86 km).

==========  =========  =========  =========  =========
Z [km]      T          P          rho        C_s
==========  =========  =========  =========  =========
0           +0.0e+00   +0.0e+00   -6.9e-07   +1.2e-05
1           +7.9e-08   +3.2e-06   -3.7e-05   +1.4e-05
3           +7.4e-07   +2.3e-06   +4.3e-06   +1.1e-05
5           -1.8e-06   +5.3e-06   -2.1e-06   -1.4e-05
10          +4.1e-07   -3.8e-06   +1.0e-06   +5.9e-06
20          -1.1e-16   +2.2e-06   -9.6e-07   -1.4e-06
25          +2.9e-07   +9.0e-06   -2.8e-06   -2.9e-06
30          +3.7e-07   +2.6e-05   +9.3e-06   -4.1e-06
40          -1.4e-06   +1.4e-05   -5.5e-06   -2.0e-06
50          +0.0e+00   +1.2e-06   -2.1e-05   -3.5e-06
60          -4.7e-07   n/a        -7.1e-06   +1.1e-05
70          -8.1e-07   -6.8e-07   -4.3e-06   +4.8e-06
80          -2.1e-06   n/a        +1.7e-06   -7.0e-06
86          -1.4e-05   +1.2e-05   -1.7e-05   n/a
90          -1.4e-05   +1.9e-05   +9.0e-05   n/a
100         +6.9e-06   -2.7e-07   +9.6e-06   n/a
110         +0.0e+00   -3.8e-05   -4.1e-05   n/a
120         +0.0e+00   -5.8e-06   +5.9e-05   n/a
150         +3.2e-06   -5.6e-07   -1.8e-04   n/a
200         -1.1e-06   -1.3e-05   -1.3e-04   n/a
300         -2.3e-06   -6.8e-06   -1.3e-04   n/a
400         -4.7e-06   -2.8e-05   -1.3e-04   n/a
500         -4.4e-06   -2.0e-05   +3.6e-05   n/a
600         +3.0e-06   -2.5e-05   -3.0e-04   n/a
700         +3.9e-07   -3.8e-05   -1.7e-04   n/a
800         +3.8e-06   -2.8e-05   -1.6e-04   n/a
900         -1.4e-06   -2.0e-05   -1.5e-06   n/a
1000        -3.1e-07   -4.7e-05   -1.1e-04   n/a
H_b=11'     -1.1e-16   +1.8e-07   n/a        n/a
H_b=20'     -1.1e-16   -6.0e-08   n/a        n/a
H_b=32'     -1.1e-16   -1.8e-08   n/a        n/a
H_b=47'     +0.0e+00   +5.0e-08   n/a        n/a
H_b=51'     +0.0e+00   +4.7e-08   n/a        n/a
H_b=71'     -1.1e-16   +1.1e-07   n/a        n/a
==========  =========  =========  =========  =========

Kernels
-------
:func:`us76_kernel` and :func:`us76_full_kernel` are ``numba.njit(cache=True)`` and take
and return floats only, so other njit code can call them. The upper table is frozen into
their compiled code as a constant; at import the module compares a fingerprint of the
frozen table with the one on disk and recompiles the kernels if they differ.
"""

from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit

from ...runtime.jit import kernel

# ---------------------------------------------------------------------------
# Constants of the standard (Table 2), SI units with kmol.
# ---------------------------------------------------------------------------
G0 = 9.80665  # m/s^2 (also g0' in m^2 / (s^2 m'))
R0 = 6356766.0  # m, effective Earth radius of the geopotential H = r0 Z / (r0 + Z)
R_STAR = 8.31432e3  # N m / (kmol K)
M0 = 28.9644  # kg / kmol
K_BOLTZMANN = 1.380622e-23  # N m / K
N_AVOGADRO = 6.022169e26  # 1 / kmol
GAMMA = 1.4  # ratio of specific heats (Table 2), also used above 86 km (see module docstring)
T0 = 288.15  # K
P0 = 101325.0  # Pa

#: Accepted geometric altitude range [m] (the standard's tables span -5 km to 1000 km).
ALTITUDE_MIN_M = -5000.0
ALTITUDE_MAX_M = 1000000.0
#: Boundary between the standard's two parts [m] (86 km geometric = 84.852 km' geopotential).
Z_86KM = 86000.0

# Table 4: geopotential bases [m'] and molecular-scale temperature gradients [K/m'].
H_BASE = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0])
LAPSE = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])

_GMR = G0 * M0 / R_STAR  # g0' M0 / R*, K/m', the hydrostatic constant of eqs 33a/b


def _layer_bases():
    """T_Mb [K] and P_b [Pa] at each base of Table 4, chained from sea level by eqs 23 and 33a/b."""
    t_b = np.empty(H_BASE.size)
    p_b = np.empty(H_BASE.size)
    t_b[0], p_b[0] = T0, P0
    for b in range(LAPSE.size):
        dh = H_BASE[b + 1] - H_BASE[b]
        t_b[b + 1] = t_b[b] + LAPSE[b] * dh
        if LAPSE[b] == 0.0:
            p_b[b + 1] = p_b[b] * np.exp(-_GMR * dh / t_b[b])
        else:
            p_b[b + 1] = p_b[b] * (t_b[b] / t_b[b + 1]) ** (_GMR / LAPSE[b])
    return t_b, p_b


T_M_BASE, P_BASE = _layer_bases()

# Table 8: M / M0 at 80.0, 80.5, ..., 86.0 km geometric.
MW_RATIO_Z0 = 80000.0
MW_RATIO_STEP = 500.0
MW_RATIO = np.array(
    [1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
     0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579]
)

# Temperature above 86 km (Table 5, eqs 25-31).
_Z8, _Z9, _Z10 = 91000.0, 110000.0, 120000.0
_T7 = 186.8673
_TC, _A_ELL, _a_ELL = 263.1905, -76.3232, -19942.9
_T9, _LK9 = 240.0, 12.0e-3
_T10, _T_INF, _LAMBDA = 360.0, 1000.0, 1.875e-5

# ---------------------------------------------------------------------------
# Upper-atmosphere table (see _us76_upper).
# ---------------------------------------------------------------------------
_TABLE_PATH = Path(__file__).resolve().parents[2] / "data" / "us76_upper.npz"
_ROWS = ("lnp", "dlnp_l", "dlnp_r", "lnrho", "dlnrho_l", "dlnrho_r")


def _load_upper_table():
    """(z0, step, 6 x N array of _ROWS) from the committed .npz, or computed if it is missing."""
    try:
        with np.load(_TABLE_PATH) as data:
            z0, step = float(data["z0"]), float(data["step"])
            rows = np.stack([np.asarray(data[name], dtype=np.float64) for name in _ROWS])
    except FileNotFoundError:
        # A checkout without the generated file still works, at ~1 s more import time.
        from ._us76_upper import build_table

        tab = build_table()
        z0, step = float(tab["z"][0]), float(tab["z"][1] - tab["z"][0])
        rows = np.stack([tab[name] for name in _ROWS])
    return z0, step, np.ascontiguousarray(rows)


_UPPER_Z0, _UPPER_STEP, _UPPER = _load_upper_table()
_UPPER_INV_STEP = 1.0 / _UPPER_STEP
_UPPER_LAST = _UPPER.shape[1] - 1


# ---------------------------------------------------------------------------
# Kernels
# ---------------------------------------------------------------------------
@kernel
def _lower_kernel(z):
    """(T, P, rho, C_s, M) for -5 km <= z < 86 km, standard part 1.2 (see module docstring)."""
    h = R0 * z / (R0 + z)  # geopotential altitude [m']
    b = 0
    while b < 6 and h >= H_BASE[b + 1]:
        b += 1
    lapse = LAPSE[b]
    t_m = T_M_BASE[b] + lapse * (h - H_BASE[b])  # eq 23
    if lapse == 0.0:
        p = P_BASE[b] * np.exp(-_GMR * (h - H_BASE[b]) / T_M_BASE[b])  # eq 33b
    else:
        p = P_BASE[b] * (T_M_BASE[b] / t_m) ** (_GMR / lapse)  # eq 33a
    ratio = 1.0
    if z > MW_RATIO_Z0:
        # Table 8, linear between entries: dissociation of O2 starts to lower M above 80 km.
        x = (z - MW_RATIO_Z0) / MW_RATIO_STEP
        i = min(int(x), MW_RATIO.size - 2)
        ratio = MW_RATIO[i] + (MW_RATIO[i + 1] - MW_RATIO[i]) * (x - i)
    rho = p * M0 / (R_STAR * t_m)  # eq 42
    a = np.sqrt(GAMMA * R_STAR * t_m / M0)  # eq 50
    return t_m * ratio, p, rho, a, M0 * ratio


@kernel
def _upper_temperature(z):
    """Kinetic temperature [K] for 86 km <= z <= 1000 km (eqs 25, 27, 29, 31)."""
    if z < _Z8:
        return _T7
    if z < _Z9:
        s = (z - _Z8) / _a_ELL
        return _TC + _A_ELL * np.sqrt(1.0 - s * s)
    if z < _Z10:
        return _T9 + _LK9 * (z - _Z9)
    xi = (z - _Z10) * (R0 + _Z10) / (R0 + z)
    return _T_INF - (_T_INF - _T10) * np.exp(-_LAMBDA * xi)


@kernel
def _hermite(x, k, t, h, row):
    """Cubic Hermite of table row `row` (ln value) with one-sided slopes rows row+1 (left), row+2 (right)."""
    t2 = t * t
    t3 = t2 * t
    return (
        (2.0 * t3 - 3.0 * t2 + 1.0) * x[row, k]
        + (t3 - 2.0 * t2 + t) * h * x[row + 2, k]  # slope leaving node k (from its right)
        + (-2.0 * t3 + 3.0 * t2) * x[row, k + 1]
        + (t3 - t2) * h * x[row + 1, k + 1]  # slope entering node k+1 (from its left)
    )


@kernel
def _upper_kernel(z):
    """(T, P, rho, C_s, M) for 86 km <= z <= 1000 km: exact T, interpolated P and rho."""
    t_k = _upper_temperature(z)
    s = (z - _UPPER_Z0) * _UPPER_INV_STEP
    k = min(int(s), _UPPER_LAST - 1)
    u = s - k
    p = np.exp(_hermite(_UPPER, k, u, _UPPER_STEP, np.intp(0)))  # typed rows: one compiled _hermite
    rho = np.exp(_hermite(_UPPER, k, u, _UPPER_STEP, np.intp(3)))
    m = rho * N_AVOGADRO * K_BOLTZMANN * t_k / p  # sum n_i M_i / sum n_i
    a = np.sqrt(GAMMA * R_STAR * t_k / m)
    return t_k, p, rho, a, m


@kernel
def us76_full_kernel(altitude_m):
    """US76 (T [K], P [Pa], rho [kg/m^3], C_s [m/s], M [kg/kmol]) at geometric altitude [m].

    Raises ValueError outside [-5000, 1000000] m or for NaN.
    """
    if not (altitude_m >= ALTITUDE_MIN_M and altitude_m <= ALTITUDE_MAX_M):
        raise ValueError("US76: altitude_m must be a number within [-5000, 1000000] m")
    if altitude_m < Z_86KM:
        return _lower_kernel(altitude_m)
    return _upper_kernel(altitude_m)


@kernel
def us76_kernel(altitude_m):
    """US76 (T [K], P [Pa], rho [kg/m^3], C_s [m/s]) at geometric altitude [m]; njit, floats only.

    C_s is eq 50 below 86 km and (1.4 R* T / M)^(1/2) with the local mean molecular
    weight M above (the standard gives none there). Raises ValueError outside
    [-5000, 1000000] m or for NaN.
    """
    t_k, p, rho, a, _ = us76_full_kernel(altitude_m)
    return t_k, p, rho, a


@njit(cache=True)
def _us76_rows(altitudes):
    out = np.empty((5, altitudes.size))
    for i in range(altitudes.size):
        t_k, p, rho, a, m = us76_full_kernel(altitudes[i])
        out[0, i] = t_k
        out[1, i] = p
        out[2, i] = rho
        out[3, i] = a
        out[4, i] = m
    return out


@kernel
def _fingerprint(rows):
    """A sum that changes with any table entry; the same code for the frozen and the loaded table."""
    acc = 0.0
    for i in range(rows.shape[0]):
        for j in range(rows.shape[1]):
            acc += rows[i, j] * (1.0 + 1e-3 * i + 1e-7 * j)
    return acc


@kernel
def _frozen_fingerprint():
    return _fingerprint(_UPPER)


# Numba keys the on-disk cache of these kernels on this file only, with _UPPER frozen in:
# a regenerated .npz would be ignored until this file changes. On a mismatch, recompile()
# drops each kernel's cache entries (and recompiles those already compiled), callees first.
_KERNELS_USING_TABLE = (_upper_kernel, us76_full_kernel, us76_kernel, _us76_rows, _frozen_fingerprint)
_UPPER_READONLY = _UPPER.view()
_UPPER_READONLY.flags.writeable = False  # typed as the frozen global is (read-only): one compiled _fingerprint
if _frozen_fingerprint() != _fingerprint(_UPPER_READONLY):  # pragma: no cover - only after regenerating the table
    for _kernel in _KERNELS_USING_TABLE:
        _kernel.recompile()


# ---------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------
class US76State(NamedTuple):
    """US76 state: floats for a scalar altitude, arrays of the altitude's shape otherwise."""

    temperature: float | np.ndarray  #: kinetic temperature [K]
    pressure: float | np.ndarray  #: pressure [Pa]
    density: float | np.ndarray  #: mass density [kg/m^3]
    speed_of_sound: float | np.ndarray  #: speed of sound [m/s]


def _checked_altitudes(altitude_m):
    z = np.asarray(altitude_m, dtype=np.float64)
    if np.isnan(z).any():
        raise ValueError("altitude_m contains NaN")
    if z.size and (z.min() < ALTITUDE_MIN_M or z.max() > ALTITUDE_MAX_M):
        raise ValueError(
            f"altitude_m must lie within [{ALTITUDE_MIN_M:.0f}, {ALTITUDE_MAX_M:.0f}] m "
            f"(US76 geometric altitude range -5 km to 1000 km), got values in [{z.min()}, {z.max()}] m"
        )
    return z


def us76(altitude_m):
    """US Standard Atmosphere 1976 at geometric altitude(s) ``altitude_m`` [m], -5 km to 1000 km.

    Returns :class:`US76State` (temperature [K], pressure [Pa], density [kg/m^3],
    speed_of_sound [m/s]) of floats for a scalar input, of arrays of the input's shape
    otherwise. Above 86 km the speed of sound is (1.4 R* T / M)^(1/2) with the local mean
    molecular weight M (the standard tabulates none there). Raises ValueError for NaN or
    an altitude outside [-5000, 1000000] m.
    """
    z = _checked_altitudes(altitude_m)
    rows = _us76_rows(np.ascontiguousarray(z.reshape(-1)))
    if z.ndim == 0:
        return US76State(float(rows[0, 0]), float(rows[1, 0]), float(rows[2, 0]), float(rows[3, 0]))
    return US76State(*(rows[i].reshape(z.shape) for i in range(4)))


def us76_molecular_weight(altitude_m):
    """Mean molecular weight M [kg/kmol] (M0 M/M0 below 86 km, sum n_i M_i / sum n_i above)."""
    z = _checked_altitudes(altitude_m)
    m = _us76_rows(np.ascontiguousarray(z.reshape(-1)))[4]
    return float(m[0]) if z.ndim == 0 else m.reshape(z.shape)
