"""The vehicle data as one bundle for the compiled kernels: fused shared-grid tables, one search per axis.

The 28 non-canard aerodynamic tables of TM-102610 share the Mach and angle-of-attack grids, and
the elevons and the rudder share the deflection grid. :func:`build_bundle` (called once by the
loader) stacks them, with the derivative tables the G&C laws read, into a few arrays whose last
axis is the coefficient slot:

    basic    [mach, alpha, B_*]                 basic coefficients, damping and beta derivatives
    surface  [S_*, mach, delta, alpha, SC_*]    elevon left, elevon right, rudder increments
    canard   [mach, delta, alpha, CA_*]         canard increments (own Mach grid, M <= 0.9)
    engine   [mach, q, phi, EN_*]               C_T and dC_T/dphi
    isp      [mach, q, phi]                     specific impulse

so that an evaluation locates each coordinate once (:func:`locate`, the rules of thesis Table 4.4)
and then reads every coefficient it needs with the same (index, weight) pairs. The interpolation
arithmetic is that of :func:`nasp_drake.model.vehicle.tables.bank_lookup` term by term (eqs 7.2-7.4,
innermost axis first), so the fused lookups give the same bits as the per-table ones.

An :class:`AeroPoint` is the scratch of one evaluation: the located intervals of its
coordinates and the partial coefficient sums before the canard terms, so that the G&C chain can
re-evaluate the model after changing only the throttle, the thrust vector or the canard.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ...runtime.jit import kernel, typed_slots
from .layout import COEFF_SIZE
from .tables import AXIS_RULES, CLAMP, TableError, locate_hinted

# ------------------------------------------------------------------ slots of the fused tables
# (typed slots: one compiled lookup for all of them, runtime.jit.typed_slots)
(BASIC_CD, BASIC_CL, BASIC_CM, BASIC_CY_BETA, BASIC_CROLL_BETA, BASIC_CN_BETA, BASIC_CROLL_P, BASIC_CROLL_R, BASIC_CM_Q, BASIC_CN_P, BASIC_CN_R,
 BASIC_DCD_DALPHA, BASIC_DCL_DALPHA, BASIC_DCM_DALPHA, BASIC_SIZE) = typed_slots(*range(15))
BASIC_SLOTS = ("CD_basic", "CL_basic", "Cm_basic", "CY_beta", "Cl_beta", "Cn_beta", "Cl_p", "Cl_r", "Cm_q", "Cn_p",
               "Cn_r", "dCD_basic/dalpha", "dCL_basic/dalpha", "dCm_basic/dalpha")

S_ELEVON_LEFT, S_ELEVON_RIGHT, S_RUDDER, S_SIZE = typed_slots(*range(4))
SURFACE_NAMES = ("elevon_left", "elevon_right", "rudder")
(SC_CD, SC_CY, SC_CL, SC_CROLL, SC_CM, SC_CN,
 SC_DCD_DDELTA, SC_DCY_DDELTA, SC_DCL_DDELTA, SC_DCROLL_DDELTA, SC_DCM_DDELTA, SC_DCN_DDELTA,
 SC_DCD_DALPHA, SC_DCL_DALPHA, SC_DCM_DALPHA, SC_SIZE) = typed_slots(*range(16))
#: table name pattern of each surface slot ({} = surface name); a surface without the table keeps zeros
SURFACE_SLOTS = ("CD_{}", "CY_{}", "CL_{}", "Cl_{}", "Cm_{}", "Cn_{}",
                 "dCD_{}/ddelta", "dCY_{}/ddelta", "dCL_{}/ddelta", "dCl_{}/ddelta", "dCm_{}/ddelta", "dCn_{}/ddelta",
                 "dCD_{}/dalpha", "dCL_{}/dalpha", "dCm_{}/dalpha")

(CA_CD, CA_CL, CA_CM, CA_DCD_DDELTA, CA_DCL_DDELTA, CA_DCM_DDELTA, CA_DCD_DALPHA, CA_DCL_DALPHA, CA_DCM_DALPHA,
 CA_SIZE) = typed_slots(*range(10))
CANARD_SLOTS = ("CD_canard", "CL_canard", "Cm_canard", "dCD_canard/ddelta", "dCL_canard/ddelta", "dCm_canard/ddelta",
                "dCD_canard/dalpha", "dCL_canard/dalpha", "dCm_canard/dalpha")

EN_CT, EN_DCT_DPHI, EN_SIZE = typed_slots(*range(3))
ENGINE_SLOTS = ("CT", "dCT/dequivalence_ratio")

# axis rules (thesis Table 4.4), compile-time constants of the kernels
_ALPHA_MODE, _ALPHA_LO, _ALPHA_HI = AXIS_RULES["alpha"][2:5]
_MACH_MODE = AXIS_RULES["mach"][2]
_DELTA_MODE = AXIS_RULES["delta"][2]
_Q_MODE = AXIS_RULES["dynamic_pressure"][2]
_PHI_MODE = AXIS_RULES["equivalence_ratio"][2]

# ------------------------------------------------------------------ aero point (evaluation scratch)
#: located coordinates of an evaluation (AeroPoint.index / weight / coord)
(AP_MACH, AP_ALPHA, AP_ELEVON_LEFT, AP_ELEVON_RIGHT, AP_RUDDER, AP_CANARD_MACH, AP_CANARD_DELTA, AP_CANARD_ALPHA,
 AP_ENGINE_MACH, AP_ENGINE_Q, AP_ENGINE_PHI, AP_ISP_MACH, AP_ISP_Q, AP_ISP_PHI, AP_SIZE) = typed_slots(*range(15))
#: values an evaluation reuses where their argument has not changed (AeroPoint.memo): the cosine and sine of the
#: angle of attack, the sideslip and the thrust elevation, each beside the angle it was computed at (NaN: none)
#: angle, then the normalised body rates p b / 2V, q c / 2V, r b / 2V of the point's air data (model.aero_point_loads)
(MEMO_ALPHA, MEMO_COS_ALPHA, MEMO_SIN_ALPHA, MEMO_BETA, MEMO_COS_BETA, MEMO_SIN_BETA, MEMO_ELEVATION,
 MEMO_COS_ELEVATION, MEMO_SIN_ELEVATION, MEMO_P_HAT, MEMO_Q_HAT, MEMO_R_HAT, MEMO_SIZE) = typed_slots(*range(13))


class VehicleBundle(NamedTuple):
    """Fused vehicle tables (SI axes) and the mass table, built once by :func:`build_bundle`."""

    mach: np.ndarray  # [-] Mach grid of the basic and surface tables
    alpha: np.ndarray  # [rad] angle-of-attack grid of the basic and surface tables
    delta: np.ndarray  # [rad] deflection grid of the elevons and rudder
    basic: np.ndarray  # (mach, alpha, BASIC_SIZE)
    surface: np.ndarray  # (S_SIZE, mach, delta, alpha, SC_SIZE)
    canard_mach: np.ndarray  # [-]
    canard_delta: np.ndarray  # [rad]
    canard_alpha: np.ndarray  # [rad]
    canard: np.ndarray  # (mach, delta, alpha, CA_SIZE)
    engine_mach: np.ndarray  # [-]
    engine_q: np.ndarray  # [Pa]
    engine_phi: np.ndarray  # [-]
    engine: np.ndarray  # (mach, q, phi, EN_SIZE), C_T in m^2
    isp_mach: np.ndarray  # [-]
    isp_q: np.ndarray  # [Pa]
    isp_phi: np.ndarray  # [-]
    isp: np.ndarray  # (mach, q, phi) [s]
    mass_table: np.ndarray  # (n, 5): mass [kg], x_cg [m], Ixx, Iyy, Izz [kg m^2]


class AeroPoint(NamedTuple):
    """Scratch of one model evaluation (see the module docstring)."""

    index: np.ndarray  # int64 (AP_SIZE): interval of each located coordinate
    weight: np.ndarray  # (AP_SIZE): its weight t
    coord: np.ndarray  # (AP_SIZE): the coordinate it was located at
    partial: np.ndarray  # (layout.COEFF_SIZE): coefficient sums before the canard terms
    memo: np.ndarray  # (MEMO_SIZE): trigonometry of the last evaluated angles (MEMO_*)


def new_aero_point() -> AeroPoint:
    """A fresh scratch (coordinates NaN: nothing located yet)."""
    return AeroPoint(np.zeros(AP_SIZE, dtype=np.int64), np.zeros(AP_SIZE), np.full(AP_SIZE, np.nan), np.zeros(COEFF_SIZE),
                    np.full(MEMO_SIZE, np.nan))


@njit(cache=True)
def new_aero_point_kernel():
    return AeroPoint(np.zeros(AP_SIZE, dtype=np.int64), np.zeros(AP_SIZE), np.full(AP_SIZE, np.nan), np.zeros(COEFF_SIZE),
                    np.full(MEMO_SIZE, np.nan))


# ------------------------------------------------------------------ building

def _same_grid(tables, names, axis_index, what):
    grids = [tables[n].grids[axis_index] for n in names if n in tables]
    first = np.asarray(grids[0], dtype=float)
    for n, g in zip([n for n in names if n in tables], grids):
        if g.shape != first.shape or not np.array_equal(g, first):
            raise TableError(f"table {n}: its {what} grid differs from the other tables' ({len(g)} vs {len(first)} "
                             "nodes); the fused kernels need one shared grid per axis")
    if first.shape[0] < 2:
        raise TableError(f"the {what} grid needs at least 2 nodes, got {first.shape[0]}")
    return np.ascontiguousarray(first)


def build_bundle(bank, mass_table) -> VehicleBundle:
    """Fuse the tables of a :class:`~nasp_drake.model.vehicle.tables.TableBank` (with its derivative tables)."""
    t = bank.tables
    missing = [n for n in BASIC_SLOTS + CANARD_SLOTS + ENGINE_SLOTS + ("Isp",) if n not in t]
    missing += [p.format(s) for s in SURFACE_NAMES[:2] for p in SURFACE_SLOTS if p.format(s) not in t]
    missing += [p.format("rudder") for p in SURFACE_SLOTS[:6] if p.format("rudder") not in t and p != "CL_{}"]
    if missing:
        raise TableError(f"the table bank lacks {missing}")
    surface_names = [p.format(s) for s in SURFACE_NAMES for p in SURFACE_SLOTS if p.format(s) in t]
    mach = _same_grid(t, list(BASIC_SLOTS) + surface_names, 0, "Mach")
    alpha = _same_grid(t, BASIC_SLOTS, 1, "angle-of-attack")
    alpha_s = _same_grid(t, surface_names, 2, "angle-of-attack")
    if not np.array_equal(alpha, alpha_s):
        raise TableError("the surface tables' angle-of-attack grid differs from the basic tables'")
    delta = _same_grid(t, surface_names, 1, "deflection")
    basic = np.stack([t[n].values for n in BASIC_SLOTS], axis=-1)
    surface = np.zeros((S_SIZE, mach.size, delta.size, alpha.size, SC_SIZE))
    for s, sname in enumerate(SURFACE_NAMES):
        for k, pattern in enumerate(SURFACE_SLOTS):
            name = pattern.format(sname)
            if name in t:
                surface[s, ..., k] = t[name].values
    canard_mach = _same_grid(t, CANARD_SLOTS, 0, "canard Mach")
    canard_delta = _same_grid(t, CANARD_SLOTS, 1, "canard deflection")
    canard_alpha = _same_grid(t, CANARD_SLOTS, 2, "canard angle-of-attack")
    canard = np.stack([t[n].values for n in CANARD_SLOTS], axis=-1)
    engine_axes = [_same_grid(t, ENGINE_SLOTS, k, w) for k, w in enumerate(("engine Mach", "engine q", "engine phi"))]
    engine = np.stack([t[n].values for n in ENGINE_SLOTS], axis=-1)
    isp_axes = [_same_grid(t, ("Isp",), k, w) for k, w in enumerate(("Isp Mach", "Isp q", "Isp phi"))]
    c = np.ascontiguousarray
    return VehicleBundle(mach, alpha, delta, c(basic), c(surface), canard_mach, canard_delta, canard_alpha, c(canard),
                         *engine_axes, c(engine), *isp_axes, c(t["Isp"].values, dtype=float),
                         c(mass_table, dtype=float))


# ------------------------------------------------------------------ kernels

# the modes and hints as typed integers, not Literal[int]: one compiled locate_hinted for all axes
@kernel
def locate_mach(grid, mach, hint):
    return locate_hinted(grid, mach, np.intp(_MACH_MODE), 0.0, 0.0, hint)


@kernel
def locate_alpha(grid, alpha, hint):
    return locate_hinted(grid, alpha, np.intp(_ALPHA_MODE), _ALPHA_LO, _ALPHA_HI, hint)


@kernel
def locate_clamped(grid, x, hint):
    return locate_hinted(grid, x, np.intp(CLAMP), 0.0, 0.0, hint)


@kernel
def bilinear(table, i0, t0, i1, t1, k):
    """table[i0.., i1.., k] interpolated as bank_lookup's 2-D case (inner axis first)."""
    lo = (1.0 - t1) * table[i0, i1, k] + t1 * table[i0, i1 + 1, k]
    hi = (1.0 - t1) * table[i0 + 1, i1, k] + t1 * table[i0 + 1, i1 + 1, k]
    return (1.0 - t0) * lo + t0 * hi


@kernel
def trilinear(table, i0, t0, i1, t1, i2, t2, k):
    """table[i0.., i1.., i2.., k] interpolated as bank_lookup's 3-D case (inner axis first)."""
    v00 = (1.0 - t2) * table[i0, i1, i2, k] + t2 * table[i0, i1, i2 + 1, k]
    v01 = (1.0 - t2) * table[i0, i1 + 1, i2, k] + t2 * table[i0, i1 + 1, i2 + 1, k]
    v10 = (1.0 - t2) * table[i0 + 1, i1, i2, k] + t2 * table[i0 + 1, i1, i2 + 1, k]
    v11 = (1.0 - t2) * table[i0 + 1, i1 + 1, i2, k] + t2 * table[i0 + 1, i1 + 1, i2 + 1, k]
    lo = (1.0 - t1) * v00 + t1 * v01
    hi = (1.0 - t1) * v10 + t1 * v11
    return (1.0 - t0) * lo + t0 * hi


@kernel
def surface_trilinear(surface, s, i0, t0, i1, t1, i2, t2, k):
    """trilinear() on surface s of the [surface, mach, delta, alpha, slot] array."""
    v00 = (1.0 - t2) * surface[s, i0, i1, i2, k] + t2 * surface[s, i0, i1, i2 + 1, k]
    v01 = (1.0 - t2) * surface[s, i0, i1 + 1, i2, k] + t2 * surface[s, i0, i1 + 1, i2 + 1, k]
    v10 = (1.0 - t2) * surface[s, i0 + 1, i1, i2, k] + t2 * surface[s, i0 + 1, i1, i2 + 1, k]
    v11 = (1.0 - t2) * surface[s, i0 + 1, i1 + 1, i2, k] + t2 * surface[s, i0 + 1, i1 + 1, i2 + 1, k]
    lo = (1.0 - t1) * v00 + t1 * v01
    hi = (1.0 - t1) * v10 + t1 * v11
    return (1.0 - t0) * lo + t0 * hi


@kernel
def point_locate(veh, point, mach, alpha, elevon_left, elevon_right, rudder):
    """Locate the shared Mach, alpha and the three surface deflections (up to 5 interval searches)."""
    point_locate_air(veh, point, mach, alpha)
    point_locate_surfaces(veh, point, elevon_left, elevon_right, rudder)


@kernel
def point_locate_air(veh, point, mach, alpha):
    """Locate the shared Mach and alpha (the state's coordinates)."""
    index, weight, coord = point.index, point.weight, point.coord
    # the last evaluation's intervals are tried first (a step moves little); the result is the search's
    i, t = locate_mach(veh.mach, mach, index[AP_MACH])
    index[AP_MACH], weight[AP_MACH], coord[AP_MACH] = i, t, mach
    i, t = locate_alpha(veh.alpha, alpha, index[AP_ALPHA])
    index[AP_ALPHA], weight[AP_ALPHA], coord[AP_ALPHA] = i, t, alpha


@kernel
def point_locate_surfaces(veh, point, elevon_left, elevon_right, rudder):
    """Locate the three surface deflections, each unless already located there (the actuators are held over a
    step: its RK4 stages locate them once)."""
    index, weight, coord = point.index, point.weight, point.coord
    if coord[AP_ELEVON_LEFT] != elevon_left:
        i, t = locate_clamped(veh.delta, elevon_left, index[AP_ELEVON_LEFT])
        index[AP_ELEVON_LEFT], weight[AP_ELEVON_LEFT], coord[AP_ELEVON_LEFT] = i, t, elevon_left
    if coord[AP_ELEVON_RIGHT] != elevon_right:
        i, t = locate_clamped(veh.delta, elevon_right, index[AP_ELEVON_RIGHT])
        index[AP_ELEVON_RIGHT], weight[AP_ELEVON_RIGHT], coord[AP_ELEVON_RIGHT] = i, t, elevon_right
    if coord[AP_RUDDER] != rudder:
        i, t = locate_clamped(veh.delta, rudder, index[AP_RUDDER])
        index[AP_RUDDER], weight[AP_RUDDER], coord[AP_RUDDER] = i, t, rudder


@kernel
def point_locate_canard(veh, point, mach, canard, alpha):
    """Locate the canard table's coordinates (its own grids), unless already located there."""
    index, weight, coord = point.index, point.weight, point.coord
    if coord[AP_CANARD_MACH] != mach:
        i, t = locate_mach(veh.canard_mach, mach, index[AP_CANARD_MACH])
        index[AP_CANARD_MACH], weight[AP_CANARD_MACH], coord[AP_CANARD_MACH] = i, t, mach
    if coord[AP_CANARD_DELTA] != canard:
        i, t = locate_clamped(veh.canard_delta, canard, index[AP_CANARD_DELTA])
        index[AP_CANARD_DELTA], weight[AP_CANARD_DELTA], coord[AP_CANARD_DELTA] = i, t, canard
    if coord[AP_CANARD_ALPHA] != alpha:
        i, t = locate_alpha(veh.canard_alpha, alpha, index[AP_CANARD_ALPHA])
        index[AP_CANARD_ALPHA], weight[AP_CANARD_ALPHA], coord[AP_CANARD_ALPHA] = i, t, alpha


@kernel
def alpha_beta_trig(point, alpha, beta):
    """(cos alpha, sin alpha, cos beta, sin beta), computed only where alpha or beta differ from the last call's
    on this point (the same calls on the same angles: the same bits). Every evaluation at one state has one
    alpha and beta: the post-step evaluation, the G&C chain's re-evaluations and its trim share them."""
    memo = point.memo
    if memo[MEMO_ALPHA] != alpha:
        memo[MEMO_ALPHA], memo[MEMO_COS_ALPHA], memo[MEMO_SIN_ALPHA] = alpha, np.cos(alpha), np.sin(alpha)
    if memo[MEMO_BETA] != beta:
        memo[MEMO_BETA], memo[MEMO_COS_BETA], memo[MEMO_SIN_BETA] = beta, np.cos(beta), np.sin(beta)
    return memo[MEMO_COS_ALPHA], memo[MEMO_SIN_ALPHA], memo[MEMO_COS_BETA], memo[MEMO_SIN_BETA]


@kernel
def elevation_trig(point, elevation):
    """(cos, sin) of the thrust elevation, computed only where it differs from the last call's on this point:
    the actuators are held over a step, so its four RK4 stages and the post-step evaluation share them."""
    memo = point.memo
    if memo[MEMO_ELEVATION] != elevation:
        memo[MEMO_ELEVATION], memo[MEMO_COS_ELEVATION], memo[MEMO_SIN_ELEVATION] = (elevation, np.cos(elevation),
                                                                                  np.sin(elevation))
    return memo[MEMO_COS_ELEVATION], memo[MEMO_SIN_ELEVATION]


@kernel
def basic_value(veh, point, k):
    """Basic-table slot k (B_*) at the located (Mach, alpha)."""
    index, weight = point.index, point.weight
    return bilinear(veh.basic, index[AP_MACH], weight[AP_MACH], index[AP_ALPHA], weight[AP_ALPHA], k)


@kernel
def basic_value_at_alpha(veh, point, k, alpha):
    """:func:`basic_value` at the located Mach and another ``alpha`` (the point itself is left as it is)."""
    index, weight = point.index, point.weight
    i, t = locate_alpha(veh.alpha, alpha, index[AP_ALPHA])
    return bilinear(veh.basic, index[AP_MACH], weight[AP_MACH], i, t, k)


@kernel
def surface_value(veh, point, s, k):
    """Surface s (S_*), slot k (SC_*) at the located (Mach, its deflection, alpha)."""
    index, weight = point.index, point.weight
    a = AP_ELEVON_LEFT + s
    return surface_trilinear(veh.surface, s, index[AP_MACH], weight[AP_MACH], index[a], weight[a],
                             index[AP_ALPHA], weight[AP_ALPHA], k)


@kernel
def surface_value_at(veh, point, s, k, deflection):
    """:func:`surface_value` at ``deflection``: the located interval when the point was located there."""
    a = AP_ELEVON_LEFT + s
    if point.coord[a] == deflection:
        return surface_value(veh, point, s, k)
    index, weight = point.index, point.weight
    i, t = locate_clamped(veh.delta, deflection, index[a])
    return surface_trilinear(veh.surface, s, index[AP_MACH], weight[AP_MACH], i, t,
                             index[AP_ALPHA], weight[AP_ALPHA], k)


@kernel
def canard_value(veh, point, k):
    """Canard slot k (CA_*) at the point's located canard coordinates (see point_locate_canard)."""
    index, weight = point.index, point.weight
    return trilinear(veh.canard, index[AP_CANARD_MACH], weight[AP_CANARD_MACH], index[AP_CANARD_DELTA],
                     weight[AP_CANARD_DELTA], index[AP_CANARD_ALPHA], weight[AP_CANARD_ALPHA], k)


@kernel
def engine_value(veh, point, k, mach, dynamic_pressure, equivalence_ratio):
    """Engine slot k (EN_*: C_T [m^2] or dC_T/dphi) at (M, q, phi); point keeps the intervals as hints."""
    index = point.index
    i0, t0 = locate_mach(veh.engine_mach, mach, index[AP_ENGINE_MACH])
    i1, t1 = locate_clamped(veh.engine_q, dynamic_pressure, index[AP_ENGINE_Q])
    i2, t2 = locate_clamped(veh.engine_phi, equivalence_ratio, index[AP_ENGINE_PHI])
    index[AP_ENGINE_MACH], index[AP_ENGINE_Q], index[AP_ENGINE_PHI] = i0, i1, i2
    return trilinear(veh.engine, i0, t0, i1, t1, i2, t2, k)


@kernel
def _engine_ct_at_knot(veh, i0, t0, i1, t1, j):
    """C_T [m^2] at the j-th equivalence-ratio knot of the engine table, at the located (Mach, q)."""
    if j < veh.engine_phi.size - 1:
        return trilinear(veh.engine, i0, t0, i1, t1, j, 0.0, EN_CT)
    return trilinear(veh.engine, i0, t0, i1, t1, j - 1, 1.0, EN_CT)


@kernel
def engine_phi_for_ct(veh, point, mach, dynamic_pressure, phi0, delta_ct, phi_max):
    """The equivalence ratio at which C_T (at this Mach and q) is C_T(phi0) + ``delta_ct`` [m^2], in [0, phi_max].

    At a fixed (M, q) the trilinear table is piecewise linear in phi with its knots at the table's phi grid, so
    the walk from phi0 along the grid, segment by segment, inverts it exactly (robust law 15: the throttle INDI
    across the stoichiometric kink, where dC_T/dphi falls by a factor of about six). Where C_T stops rising (or
    falling) before reaching the target, the walk stops at the knot where it does; at 0 and phi_max it stops
    there. Only the engine slot C_T is read, and no interval search depends on a hint (same bits on both paths).
    """
    index = point.index
    i0, t0 = locate_mach(veh.engine_mach, mach, index[AP_ENGINE_MACH])
    i1, t1 = locate_clamped(veh.engine_q, dynamic_pressure, index[AP_ENGINE_Q])
    grid = veh.engine_phi
    n = grid.size
    i2, t2 = locate_clamped(grid, phi0, index[AP_ENGINE_PHI])
    index[AP_ENGINE_MACH], index[AP_ENGINE_Q], index[AP_ENGINE_PHI] = i0, i1, i2
    ct = trilinear(veh.engine, i0, t0, i1, t1, i2, t2, EN_CT)
    target = ct + delta_ct
    phi = min(max(phi0, 0.0), phi_max)
    if delta_ct > 0.0:
        j = i2 + 1
        while j < n and phi < phi_max:
            knot = grid[j]
            if knot > phi_max:  # the last piece ends at phi_max, inside this segment
                w = (phi_max - grid[j - 1]) / (knot - grid[j - 1])
                ck, knot = trilinear(veh.engine, i0, t0, i1, t1, j - 1, w, EN_CT), phi_max
            else:
                ck = _engine_ct_at_knot(veh, i0, t0, i1, t1, j)
            if knot > phi:
                if ck <= ct:
                    break  # C_T stops rising: more fuel gives no more thrust
                if ck >= target:
                    return phi + (target - ct) * (knot - phi) / (ck - ct)
                phi, ct = knot, ck
            j += 1
        return phi
    if delta_ct < 0.0:
        j = i2 if grid[i2] < phi else i2 - 1
        while j >= 0:
            knot = grid[j]
            ck = _engine_ct_at_knot(veh, i0, t0, i1, t1, j)
            if ck >= ct:
                break  # C_T stops falling
            if ck <= target:
                return max(phi + (target - ct) * (knot - phi) / (ck - ct), 0.0)
            phi, ct = knot, ck
            j -= 1
        return max(phi, 0.0)
    return phi


@kernel
def isp_value(veh, point, mach, dynamic_pressure, equivalence_ratio):
    """Specific impulse [s] at (M, q, phi); point keeps the intervals as hints."""
    index = point.index
    i0, t0 = locate_mach(veh.isp_mach, mach, index[AP_ISP_MACH])
    i1, t1 = locate_clamped(veh.isp_q, dynamic_pressure, index[AP_ISP_Q])
    i2, t2 = locate_clamped(veh.isp_phi, equivalence_ratio, index[AP_ISP_PHI])
    index[AP_ISP_MACH], index[AP_ISP_Q], index[AP_ISP_PHI] = i0, i1, i2
    tab = veh.isp
    v00 = (1.0 - t2) * tab[i0, i1, i2] + t2 * tab[i0, i1, i2 + 1]
    v01 = (1.0 - t2) * tab[i0, i1 + 1, i2] + t2 * tab[i0, i1 + 1, i2 + 1]
    v10 = (1.0 - t2) * tab[i0 + 1, i1, i2] + t2 * tab[i0 + 1, i1, i2 + 1]
    v11 = (1.0 - t2) * tab[i0 + 1, i1 + 1, i2] + t2 * tab[i0 + 1, i1 + 1, i2 + 1]
    lo = (1.0 - t1) * v00 + t1 * v01
    hi = (1.0 - t1) * v10 + t1 * v11
    return (1.0 - t0) * lo + t0 * hi


@kernel
def mass_properties(mass_table, mass):
    """(x_cg [m], Ixx, Iyy, Izz [kg m^2]) at ``mass`` (eq 7.2, clamped), as tables.mass_lookup without an array."""
    i, t = locate_hinted(mass_table[:, 0], mass, np.intp(CLAMP), 0.0, 0.0, np.intp(-1))
    return ((1.0 - t) * mass_table[i, 1] + t * mass_table[i + 1, 1],
            (1.0 - t) * mass_table[i, 2] + t * mass_table[i + 1, 2],
            (1.0 - t) * mass_table[i, 3] + t * mass_table[i + 1, 3],
            (1.0 - t) * mass_table[i, 4] + t * mass_table[i + 1, 4])
