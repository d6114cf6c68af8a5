"""Precomputation of the US Standard Atmosphere 1976 above 86 km (NOAA-S/T 76-1562, part 1.3).

Above 86 km the standard defines the kinetic temperature T(Z) in closed form
(eqs 25-32) but pressure and density only through the number densities of six
species (N2, O, O2, Ar, He, H), each the solution of a vertical diffusion
equation (section 1.3, eqs 36-40, Tables 6 and 7) that has to be integrated
numerically from the 86 km boundary values. This module does that integration
once and writes the result as a table that :mod:`nasp_drake.model.environment.atmosphere`
interpolates at run time.

Regenerate the committed table with::

    python -m nasp_drake.model.environment._us76_upper          # writes nasp_drake/data/us76_upper.npz

The atmosphere module compares a fingerprint of the table frozen into its cached
numba kernels with the file at import and recompiles them on a mismatch; cached njit
code of other modules that calls those kernels is not covered (clear its
``__pycache__/*.nbi|nbc`` after regenerating). ``tests/test_atmosphere.py`` checks
that the committed file equals a fresh build.

Method
------
* Geometric altitude Z in metres throughout; g(Z) = g0 (r0 / (r0 + Z))^2 (eq 17).
* N2: n = n7 (T7 / T) exp(-int M g / (R* T) dZ), with M = M0 below 100 km
  (the gas is still mixed there) and M = M_N2 above.
* O, O2, Ar, He (integrand f_i of eq 36):
  n_i = n_i7 (T7 / T) exp(-int [g / (R* T) D_i / (D_i + K) (M_i + M K / D_i + alpha_i R* (dT/dZ) / g)
  + v_i / (D_i + K)] dZ), with
  - D_i = a_i (T / 273.15)^b_i / n (Table 6), n the number density of the
    gases the species diffuses through: N2 for O and O2; N2 + O + O2 for Ar and He;
  - M = M0 below 100 km, above it the mean molecular weight of those same gases
    (Pietrobon's reading of the standard; taking M = M_N2 for every species instead,
    as the ussa1976 package does, moves P at 1000 km from -5e-5 to -7e-4 of the table);
  - eddy diffusion K(Z): 120 m^2/s to 95 km, K7 exp(1 - 400 / (400 - (Z - 95)^2)) (Z in km)
    to 115 km, 0 above;
  - the transport term (eq 37, Table 7) v_i / (D_i + K) = Q_i (Z - U_i)^2 exp(-W_i (Z - U_i)^3)
    plus, for O below 97 km only, q_O (u_O - Z)^2 exp(-w_O (u_O - Z)^3).
* H (tau of eq 40), with K = 0 and n = N2 + O + O2 + Ar + He in D_H: from 150 to 500 km
  n_H = [n_H11 - int_{Z11}^{Z} phi / D_H (T / T11)^(1 + alpha_H) exp(tau) dZ]
  (T11 / T)^(1 + alpha_H) exp(-tau), tau = int_{Z11}^{Z} M_H g / (R* T) dZ, Z11 = 500 km,
  n_H11 = 8.0e10 m^-3, phi = 7.2e11 m^-2 s^-1, T11 = T(500 km) = 999.2356 K. Above
  500 km (the exosphere) the flux integral is not continued:
  n_H = n_H11 (T11 / T)^(1 + alpha_H) exp(-tau), which reproduces the standard's
  tabulated n_H there (4.967e10 m^-3 at 1000 km; continuing the flux integral would
  lower it by 0.3 %, and P by 3e-4), as in Pietrobon's and ussa1976's implementations.
  Below 150 km the standard carries no H (n_H = 0): this makes p and rho step by
  about 7e-6 and 3e-7 (relative) at 150 km, which the table keeps.

The system is integrated as one ODE (the species are coupled only through the
background densities) with DOP853 at rtol 1e-12, restarted at every altitude where
an integrand changes form (91, 95, 97, 100, 110, 115, 120, 150, 500 km) so that no
step straddles a kink or a jump. The table holds, on a uniform 100 m grid from 86 to
1000 km, ln p and ln rho and their derivatives d/dZ from the left and from the right
of each node (they differ at 100 km, where M changes, and at 150 km) for cubic
Hermite interpolation.
"""

from pathlib import Path

import numpy as np

# ---------------------------------------------------------------------------
# Constants of the standard (Table 2 and parts 1.2-1.3), SI units.
# ---------------------------------------------------------------------------
K_BOLTZMANN = 1.380622e-23  # N m / K
N_AVOGADRO = 6.022169e26  # 1 / kmol
R_STAR = 8.31432e3  # N m / (kmol K); not exactly k * N_A, as the standard notes
G0 = 9.80665  # m / s^2
R0 = 6356766.0  # m, effective Earth radius for geopotential
M0 = 28.9644  # kg / kmol, sea-level mean molecular weight

#: Species order used in every array below.
SPECIES = ("N2", "O", "O2", "Ar", "He", "H")
M_SPECIES = np.array([28.0134, 15.9994, 31.9988, 39.948, 4.0026, 1.00797])  # kg / kmol
#: Number densities at Z7 = 86 km (Table 9 / appendix A of the standard), N2..He [m^-3].
N7 = np.array([1.129794e20, 8.6e16, 3.030898e19, 1.351400e18, 7.581730e14])
N_H11 = 8.0e10  # m^-3, H at Z11 = 500 km
PHI_H = 7.2e11  # m^-2 s^-1, upward flux of H

# Table 6: molecular diffusion D_i = a_i / n (T / 273.15)^b_i and thermal diffusion alpha_i.
A_DIFF = np.array([0.0, 6.986e20, 4.863e20, 4.487e20, 1.700e21, 3.305e21])  # m^-1 s^-1
B_DIFF = np.array([0.0, 0.750, 0.750, 0.870, 0.691, 0.500])
ALPHA = np.array([0.0, 0.0, 0.0, 0.0, -0.40, -0.25])

# Table 7: vertical flux terms, km units converted to metres.
Q_FLUX = np.array([0.0, -5.809644e-4, 1.366212e-4, 9.434079e-5, -2.457369e-4]) * 1e-9  # m^-3
U_FLUX = np.array([0.0, 56.90311, 86.0, 86.0, 86.0]) * 1e3  # m
W_FLUX = np.array([0.0, 2.706240e-5, 8.333333e-5, 8.333333e-5, 6.666667e-4]) * 1e-9  # m^-3
Q_O_LOW = -3.416248e-3 * 1e-9  # m^-3, second flux term of O, below u_O only
U_O_LOW = 97.0e3  # m
W_O_LOW = 5.008765e-4 * 1e-9  # m^-3

# Temperature-height profile above 86 km (Table 5, eqs 23-31).
Z7, Z8, Z9, Z10, Z11, Z12 = 86.0e3, 91.0e3, 110.0e3, 120.0e3, 500.0e3, 1000.0e3
T7 = 186.8673  # K, isothermal 86-91 km
TC, A_ELL, a_ELL = 263.1905, -76.3232, -19.9429e3  # K, K, m: elliptical 91-110 km
T9, LK9 = 240.0, 12.0e-3  # K, K/m: linear 110-120 km
T10, T_INF, LAMBDA = 360.0, 1000.0, 0.01875e-3  # K, K, 1/m: exponential 120-1000 km

# Eddy diffusion K(Z).
K7 = 1.2e2  # m^2 / s
Z_EDDY, Z_EDDY_TOP = 95.0e3, 115.0e3  # m
Z_M_SWITCH = 100.0e3  # m, below: mixed (M = M0) in the N2 and K terms
Z_H_BOTTOM = 150.0e3  # m

#: Altitudes at which an integrand changes form; the integration restarts there.
BREAKS = np.array([86.0, 91.0, 95.0, 97.0, 100.0, 110.0, 115.0, 120.0, 150.0, 500.0, 1000.0]) * 1e3

#: Grid of the stored table [m].
GRID_STEP = 100.0

TABLE_PATH = Path(__file__).resolve().parents[2] / "data" / "us76_upper.npz"


def temperature(z):
    """Kinetic temperature T [K] and dT/dZ [K/m] at geometric altitude z [m], 86 km <= z <= 1000 km.

    Eqs 25-26 (isothermal), 27-28 (elliptical), 29-30 (linear), 31-32 (exponential,
    xi = (Z - Z10)(r0 + Z10) / (r0 + Z)). Scalar; the same T formulas are in the
    njit kernel of :mod:`atmosphere`.
    """
    if z < Z8:
        return T7, 0.0
    if z < Z9:
        s = (z - Z8) / a_ELL
        root = np.sqrt(1.0 - s * s)
        return TC + A_ELL * root, -A_ELL * s / (a_ELL * root)
    if z < Z10:
        return T9 + LK9 * (z - Z9), LK9
    ratio = (R0 + Z10) / (R0 + z)
    e = (T_INF - T10) * np.exp(-LAMBDA * (z - Z10) * ratio)
    return T_INF - e, LAMBDA * ratio * ratio * e


def eddy_diffusion(z, below_eddy_top):
    """Eddy-diffusion coefficient K [m^2/s]; below_eddy_top selects the side at 115 km."""
    if z < Z_EDDY:
        return K7
    if below_eddy_top:
        dz_km = (z - Z_EDDY) * 1e-3
        denominator = 400.0 - dz_km * dz_km
        # K -> 0 as Z -> 115 km from below; at 115 km itself the limit, not a division by 0.
        return K7 * np.exp(1.0 - 400.0 / denominator) if denominator > 0.0 else 0.0
    return 0.0


def _flux_term(i, z):
    """v_i / (D_i + K) [1/m] for i in O, O2, Ar, He (eq 37, Table 7)."""
    d = z - U_FLUX[i]
    v = Q_FLUX[i] * d * d * np.exp(-W_FLUX[i] * d * d * d)
    if i == 1 and z < U_O_LOW:
        d = U_O_LOW - z
        v += Q_O_LOW * d * d * np.exp(-W_O_LOW * d * d * d)
    return v


class _Segment:
    """Which side of each switch altitude an integration segment lies on (its midpoint decides)."""

    def __init__(self, z_lo, z_hi):
        mid = 0.5 * (z_lo + z_hi)
        self.mixed = mid < Z_M_SWITCH
        self.below_eddy_top = mid < Z_EDDY_TOP
        self.has_h = mid > Z_H_BOTTOM
        self.h_flux = mid < Z11


def _densities(z, y):
    """N2..He number densities [m^-3] from the state y (y[i] = int f_i dZ from 86 km)."""
    t, _ = temperature(z)
    return N7 * (T7 / t) * np.exp(-y[:5])


def _log_derivatives(z, y, seg):
    """f_i = -d ln(n_i T) / dZ [1/m] for N2..He (eq 36 for O..He), and tau' and J' of the H integrals."""
    t, dt = temperature(z)
    g = G0 * (R0 / (R0 + z)) ** 2
    n = _densities(z, y)
    k_eddy = eddy_diffusion(z, seg.below_eddy_top)
    f = np.empty(7)
    f[0] = (M0 if seg.mixed else M_SPECIES[0]) * g / (R_STAR * t)
    for i in range(1, 5):
        # Background gas of species i, in the standard's order of computation.
        bg = n[0:1] if i <= 2 else n[0:3]
        n_bg = bg.sum()
        m_bg = M0 if seg.mixed else float((bg * M_SPECIES[: bg.size]).sum() / n_bg)
        d = A_DIFF[i] * (t / 273.15) ** B_DIFF[i] / n_bg
        f[i] = (g / (R_STAR * t)) * d / (d + k_eddy) * (
            M_SPECIES[i] + m_bg * k_eddy / d + ALPHA[i] * R_STAR * dt / g
        ) + _flux_term(i, z)
    if seg.has_h:
        # tau' (eq 40) and J' = phi T^(1+alpha) e^tau / D_H, tau measured from 150 km.
        f[5] = M_SPECIES[5] * g / (R_STAR * t)
        if seg.h_flux:
            d_h = A_DIFF[5] * (t / 273.15) ** B_DIFF[5] / n.sum()
            f[6] = PHI_H * t ** (1.0 + ALPHA[5]) * np.exp(y[5]) / d_h
        else:
            f[6] = 0.0
    else:
        f[5] = 0.0
        f[6] = 0.0
    return f


def integrate(step=GRID_STEP, rtol=1e-12, atol=1e-14):
    """Integrate the species equations from 86 to 1000 km on a grid of spacing ``step`` [m].

    Returns (z [m], y, dy_l, dy_r): the state y = (int f_N2, ..., int f_He, tau, J) at
    each node and its derivative dy/dZ from below (``dy_l``) and from above (``dy_r``),
    NaN where a node has no such side.
    """
    from scipy.integrate import solve_ivp

    z_grid = Z7 + step * np.arange(int(round((Z12 - Z7) / step)) + 1)
    nz = z_grid.size
    y_nodes = np.empty((nz, 7))
    dy_l = np.full((nz, 7), np.nan)
    dy_r = np.full((nz, 7), np.nan)
    y0 = np.zeros(7)
    y_nodes[0] = y0
    for z_lo, z_hi in zip(BREAKS[:-1], BREAKS[1:]):
        seg = _Segment(z_lo, z_hi)
        inside = (z_grid >= z_lo - 1e-6) & (z_grid <= z_hi + 1e-6)
        sol = solve_ivp(
            lambda z, y: _log_derivatives(z, y, seg),
            (z_lo, z_hi),
            y0,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            t_eval=z_grid[inside],
        )
        if not sol.success:
            raise RuntimeError(f"US76 upper-atmosphere integration failed on [{z_lo}, {z_hi}] m: {sol.message}")
        idx = np.nonzero(inside)[0]
        y_nodes[idx] = sol.y.T
        for j, k in enumerate(idx):
            d = _log_derivatives(z_grid[k], sol.y[:, j], seg)
            # dy/dZ; at a segment's first node this is the derivative from above,
            # at its last node the one from below.
            if k != idx[-1]:
                dy_r[k] = d
            if k != idx[0]:
                dy_l[k] = d
        y0 = sol.y[:, -1].copy()
        if z_hi == Z_H_BOTTOM:
            y0[5:] = 0.0  # tau and J start at 150 km
    return z_grid, y_nodes, dy_l, dy_r


def _h_density(z_grid, y_nodes, dy, from_below=False):
    """n_H [m^-3] and dn_H/dZ on the grid from the tau and J integrals (section 1.3, H equation).

    ``from_below`` gives the limits from below, where the 150 km node has no H yet.
    """
    t = np.array([temperature(z)[0] for z in z_grid])
    dt = np.array([temperature(z)[1] for z in z_grid])
    a1 = 1.0 + ALPHA[5]
    k11 = int(np.argmin(np.abs(z_grid - Z11)))
    tau, jint = y_nodes[:, 5], y_nodes[:, 6]
    # n_H T^(1+a) e^tau is constant above 500 km and changes by -J' below (the H equation rearranged).
    c11 = N_H11 * t[k11] ** a1 * np.exp(tau[k11])
    weight = t**a1 * np.exp(tau)
    has_h = z_grid > Z_H_BOTTOM if from_below else z_grid >= Z_H_BOTTOM
    n_h = np.where(has_h, (c11 + jint[k11] - np.minimum(jint, jint[k11])) / weight, 0.0)
    dn_h = np.where(
        has_h,
        -dy[:, 6] / weight - n_h * (dy[:, 5] + a1 * dt / t),
        0.0,
    )
    return n_h, np.nan_to_num(dn_h)


def build_table(step=GRID_STEP, rtol=1e-12, atol=1e-14):
    """Compute the interpolation table: dict of arrays (see module docstring)."""
    z_grid, y_nodes, dy_l, dy_r = integrate(step, rtol, atol)
    t = np.array([temperature(z)[0] for z in z_grid])
    dt = np.array([temperature(z)[1] for z in z_grid])
    n = np.empty((6, z_grid.size))
    n[:5] = N7[:, None] * (T7 / t)[None, :] * np.exp(-y_nodes[:, :5].T)
    out = {"z": z_grid, "temperature": t}
    for side, dy in (("l", dy_l), ("r", dy_r)):
        n_h, dn_h = _h_density(z_grid, y_nodes, np.nan_to_num(dy), from_below=side == "l")
        n[5] = n_h
        dlnn = np.empty_like(n)
        dlnn[:5] = -dt / t - np.nan_to_num(dy[:, :5]).T  # d ln n_i / dZ
        # dN/dZ and d(rho N_A)/dZ, with H added as dn_H/dZ directly (n_H may be 0).
        dN = (n[:5] * dlnn[:5]).sum(axis=0) + dn_h
        dmass = (M_SPECIES[:5, None] * n[:5] * dlnn[:5]).sum(axis=0) + M_SPECIES[5] * dn_h
        N = n.sum(axis=0)
        mass = (M_SPECIES[:, None] * n).sum(axis=0)
        out[f"dlnp_{side}"] = dN / N + dt / t
        out[f"dlnrho_{side}"] = dmass / mass
    # Node values include H at 150 km, as the standard's tables do (H present for Z >= 150 km).
    n[5] = _h_density(z_grid, y_nodes, np.nan_to_num(dy_l))[0]
    N = n.sum(axis=0)
    out["number_density"] = n
    out["lnp"] = np.log(N * K_BOLTZMANN * t)
    out["lnrho"] = np.log((M_SPECIES[:, None] * n).sum(axis=0) / N_AVOGADRO)
    # First and last nodes have one side only: use it for both.
    for name in ("dlnp", "dlnrho"):
        out[f"{name}_l"][0] = out[f"{name}_r"][0]
        out[f"{name}_r"][-1] = out[f"{name}_l"][-1]
    return out


def write_table(path=TABLE_PATH):
    """Build the table and write it to ``path`` (compressed .npz)."""
    tab = build_table()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path,
        z0=tab["z"][0],
        step=tab["z"][1] - tab["z"][0],
        lnp=tab["lnp"],
        dlnp_l=tab["dlnp_l"],
        dlnp_r=tab["dlnp_r"],
        lnrho=tab["lnrho"],
        dlnrho_l=tab["dlnrho_l"],
        dlnrho_r=tab["dlnrho_r"],
        number_density_1km=tab["number_density"][:, :: int(round(1000.0 / GRID_STEP))],
        species=np.array(SPECIES),
    )
    return path


if __name__ == "__main__":
    print(f"wrote {write_table()}")
