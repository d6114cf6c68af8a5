"""Attitude control (thesis section 6.2.2): NDI body-rate commands and INDI surface / RCS commands."""

import math
from typing import NamedTuple

import numpy as np
from numba import carray, cfunc, njit
from numba.types import CPointer, ExternalFunction, float64, void, voidptr
from llvmlite.binding import add_symbol
from numba.extending import get_cython_function_address

from ..runtime.jit import kernel


@kernel
def body_rate_command_xyz(nu_bank, nu_alpha, nu_beta, alpha, beta, bank, gamma, gammadot, chidot, omega_v_i_b):
    """Commanded body rates (p, q, r) [rad/s] (eqs 6.23-6.27), derived for this package's frame conventions.

    The body rate is the sum of the rates of the chain V -> TG (heading about z_V, flight-path
    angle about y_TG), TG -> AG (bank about x), AG -> B (sideslip about -z_A, alpha about y_B),
    plus the rotation of the vertical frame itself w.r.t. inertial space (Earth rotation and
    transport rate, ``omega_v_i_b`` in body axes), which the thesis neglects (eq 6.25):

        omega_B = C_B_A ([nu_bank, 0, 0] + C_x(bank) [-chidot sin(gamma), gammadot, chidot cos(gamma)])
                  + [sin(alpha) nu_beta, nu_alpha, -cos(alpha) nu_beta] + omega_v_i_b.

    At alpha = beta = 0 a bank rate is a pure roll rate p, an alpha rate a pitch rate q and a
    sideslip rate a negative yaw rate r (positive sideslip = nose left of the wind).
    """
    return body_rate_command_trig(nu_bank, nu_alpha, nu_beta, math.cos(alpha), math.sin(alpha), math.cos(beta),
                                  math.sin(beta), math.cos(bank), math.sin(bank), math.cos(gamma), math.sin(gamma),
                                  gammadot, chidot, omega_v_i_b)


@kernel
def body_rate_command_trig(nu_bank, nu_alpha, nu_beta, ca, sa, cb, sb, cs, ss, cg, sg, gammadot, chidot, omega_v_i_b):
    """:func:`body_rate_command_xyz` given the cosines and sines of alpha, beta, the bank and gamma."""
    # trajectory-frame rotation rate in TG axes, then rotated into AG by C_AG_TG = C_x(bank)
    t0 = -chidot * sg
    t1 = gammadot
    t2 = chidot * cg
    a0 = nu_bank + t0
    a1 = cs * t1 + ss * t2
    a2 = -ss * t1 + cs * t2
    # C_B_A = C_y(alpha) C_z(-beta)
    k0 = cb * a0 - sb * a1
    k1 = sb * a0 + cb * a1
    k2 = a2
    return (ca * k0 - sa * k2 + sa * nu_beta + omega_v_i_b[0],
            k1 + nu_alpha + omega_v_i_b[1],
            sa * k0 + ca * k2 - ca * nu_beta + omega_v_i_b[2])


@njit(cache=True)
def body_rate_command(nu_bank, nu_alpha, nu_beta, alpha, beta, bank, gamma, gammadot, chidot, omega_v_i_b):
    """:func:`body_rate_command_xyz` as a new array [p, q, r] (for callers outside the hot loop)."""
    out = np.empty(3)
    out[0], out[1], out[2] = body_rate_command_xyz(nu_bank, nu_alpha, nu_beta, alpha, beta, bank, gamma, gammadot,
                                                   chidot, omega_v_i_b)
    return out


class SolveScratch(NamedTuple):
    """Work arrays of :func:`indi_increment_into` (allocated once, :func:`new_solve_scratch`)."""

    effectiveness: np.ndarray  # (3, 3) dM/du of the instant
    b: np.ndarray  # (3, 3) I^-1 dM/du, C order
    a_f: np.ndarray  # (9,) the same in Fortran order, overwritten by LAPACK's LU factors
    rhs: np.ndarray  # (3,) nu - omegadot0, overwritten by the solution
    three: np.ndarray  # int32 [3]: LAPACK's n, lda and ldb
    one: np.ndarray  # int32 [1]: nrhs
    info: np.ndarray  # int32 [1]
    ipiv: np.ndarray  # int32 (3,) pivots


@njit(cache=True)
def new_solve_scratch():
    return SolveScratch(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(9), np.zeros(3), np.full(1, 3, dtype=np.int32),
                        np.ones(1, dtype=np.int32), np.zeros(1, dtype=np.int32), np.zeros(3, dtype=np.int32))


@cfunc(void(CPointer(float64), CPointer(float64), CPointer(float64)), cache=True)
def _least_squares_c(b_ptr, rhs_ptr, out_ptr):
    """Minimum-norm least-squares solution out = pinv(b) rhs of the singular case (3x3, C order).

    np.linalg.pinv allocates, so it runs in a C function compiled with numba's runtime: the
    kernels around it are compiled without it (nasp_drake.runtime.jit) and call it by its symbol.
    """
    b = carray(b_ptr, (3, 3))
    rhs = carray(rhs_ptr, 3)
    out = carray(out_ptr, 3)
    du = np.linalg.pinv(b, rcond=1e-9) @ rhs
    for i in range(3):
        out[i] = du[i]


# External C functions called by symbol name (a ctypes pointer as a global would stop numba caching every
# kernel above them). LAPACK dgesv (LU with partial pivoting) is the routine numba's np.linalg.solve calls,
# from the same library (scipy's LAPACK) with the same column-major input: the same bits, without solve's
# three temporary arrays.
_DGESV_SYMBOL = "nasp_drake_lapack_dgesv"
_LEAST_SQUARES_SYMBOL = "nasp_drake_least_squares_3x3"
add_symbol(_DGESV_SYMBOL, get_cython_function_address("scipy.linalg.cython_lapack", "dgesv"))
add_symbol(_LEAST_SQUARES_SYMBOL, _least_squares_c.address)
_dgesv = ExternalFunction(_DGESV_SYMBOL, void(*([voidptr] * 8)))
_least_squares = ExternalFunction(_LEAST_SQUARES_SYMBOL, void(voidptr, voidptr, voidptr))


@kernel
def indi_increment_into(inertia, nu, omegadot0, work, out):
    """Delta u = (I^-1 dM/du)^-1 (nu - omegadot0) (eqs 6.29, 6.33, 6.44) for a diagonal inertia, into ``out``.

    dM/du is ``work.effectiveness`` (a :class:`SolveScratch`). Where the effectiveness matrix is
    singular (an axis without control power, e.g. at a Mach number where a derivative table is
    flat) the minimum-norm least-squares increment is used, so the controllable axes are still
    controlled; zeros when there is no effectiveness at all. Non-finite inputs raise where
    np.linalg.solve raised (ValueError here).
    """
    b, rhs, a_f = work.b, work.rhs, work.a_f
    scale = 0.0
    b_finite = True
    for i in range(3):
        for j in range(3):
            b[i, j] = work.effectiveness[i, j] / inertia[i]
            a_f[i + 3 * j] = b[i, j]
            scale = max(scale, abs(b[i, j]))
            b_finite = b_finite and math.isfinite(b[i, j])
    rhs_finite = True
    for i in range(3):
        rhs[i] = nu[i] - omegadot0[i]
        rhs_finite = rhs_finite and math.isfinite(rhs[i])
    # the cases in np.linalg.solve's / pinv's order: a non-finite matrix raises, a zero one gives zeros, a
    # singular one the least-squares increment, a non-finite rate error raises before the LU solve
    if not b_finite:
        raise ValueError("indi_increment: the effectiveness matrix is not finite (inf or NaN)")
    det = (b[0, 0] * (b[1, 1] * b[2, 2] - b[1, 2] * b[2, 1]) - b[0, 1] * (b[1, 0] * b[2, 2] - b[1, 2] * b[2, 0])
           + b[0, 2] * (b[1, 0] * b[2, 1] - b[1, 1] * b[2, 0]))
    if scale == 0.0:
        for i in range(3):
            out[i] = 0.0
        return
    if abs(det) < 1e-9 * scale ** 3:
        _least_squares(b.ctypes, rhs.ctypes, out.ctypes)
        return
    if not rhs_finite:
        raise ValueError("indi_increment: the rate error nu - omegadot0 is not finite (inf or NaN)")
    work.info[0] = 0
    three = work.three.ctypes
    _dgesv(three, work.one.ctypes, a_f.ctypes, three, work.ipiv.ctypes, rhs.ctypes, three, work.info.ctypes)
    if work.info[0] != 0:  # exactly singular after all (np.linalg.solve raised here): least squares
        for i in range(3):
            rhs[i] = nu[i] - omegadot0[i]
        _least_squares(b.ctypes, rhs.ctypes, out.ctypes)
        return
    for i in range(3):
        out[i] = rhs[i]


@njit(cache=True)
def indi_increment(effectiveness, inertia, nu, omegadot0):
    """:func:`indi_increment_into` as a new array (for callers outside the hot loop)."""
    work = new_solve_scratch()
    work.effectiveness[:] = effectiveness
    out = np.empty(3)
    indi_increment_into(inertia, nu, omegadot0, work, out)
    return out


@kernel
def surface_effectiveness(dynamic_pressure, s_ref, b_ref, c_ref, x_cg, alpha,
                          dcl_del, dcl_der, dcl_dr, dcm_del, dcm_der, dcn_dr, dcy_dr,
                          dcd_del, dcd_der, dclift_del, dclift_der, m):
    """dM/du of left elevon, right elevon, rudder (eq 6.31 with C_Z of eq 6.32), per radian, into ``m`` (3, 3).

    Rolling row: all three surfaces; pitching row: the elevons with the force-moment transfer
    -C_Z x_cg (the rudder's pitch effect neglected); yawing row: the rudder with +C_Y x_cg
    (the elevons' yaw effect neglected), as the thesis assumes.
    """
    surface_effectiveness_trig(dynamic_pressure, s_ref, b_ref, c_ref, x_cg, math.sin(alpha), math.cos(alpha), dcl_del,
                               dcl_der, dcl_dr, dcm_del, dcm_der, dcn_dr, dcy_dr, dcd_del, dcd_der, dclift_del,
                               dclift_der, m)


@kernel
def surface_effectiveness_trig(dynamic_pressure, s_ref, b_ref, c_ref, x_cg, sa, ca, dcl_del, dcl_der, dcl_dr, dcm_del,
                               dcm_der, dcn_dr, dcy_dr, dcd_del, dcd_der, dclift_del, dclift_der, m):
    """:func:`surface_effectiveness` given the sine and cosine of alpha."""
    qs = dynamic_pressure * s_ref
    cz_del = -dcd_del * sa - dclift_del * ca
    cz_der = -dcd_der * sa - dclift_der * ca
    for i in range(3):
        for j in range(3):
            m[i, j] = 0.0
    m[0, 0] = qs * b_ref * dcl_del
    m[0, 1] = qs * b_ref * dcl_der
    m[0, 2] = qs * b_ref * dcl_dr
    m[1, 0] = qs * (c_ref * dcm_del - cz_del * x_cg)
    m[1, 1] = qs * (c_ref * dcm_der - cz_der * x_cg)
    m[2, 2] = qs * (b_ref * dcn_dr + dcy_dr * x_cg)


@kernel
def rcs_effectiveness(dynamic_pressure, s_ref, b_ref, c_ref, m):
    """dM_RCS/dC_RCS = diag(q S b, q S c, q S b) (eq 6.45), into ``m`` (3, 3)."""
    for i in range(3):
        for j in range(3):
            m[i, j] = 0.0
    qs = dynamic_pressure * s_ref
    m[0, 0] = qs * b_ref
    m[1, 1] = qs * c_ref
    m[2, 2] = qs * b_ref


@kernel
def limit_command(previous, command, max_step, lower, upper):
    """Rate limit (at most ``max_step`` change per update, section 6.3.1) then position limit."""
    step = min(max(command - previous, -max_step), max_step)
    return min(max(previous + step, lower), upper)


@kernel
def pull_up_max_step(max_step, dynamic_pressure, dynamic_pressure_limit):
    """Deflection change allowed per update from the pull-up on: 4 deg q / q_c (eq 6.43)."""
    return max_step * dynamic_pressure / dynamic_pressure_limit
