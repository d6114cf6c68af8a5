"""Point-mass plus J2 gravity of the Earth in the inertial frame (thesis section 4.1.2).

The potential (eq 4.5 truncated at n = 2, m = 0) is

    U(r, delta) = mu / r * [1 - J2 (R/r)^2 P2(sin delta)],   P2(x) = (3 x^2 - 1) / 2,

with delta the geocentric latitude, z / r = sin(delta). J2 is zonal, so the
potential is symmetric about the Earth's rotation axis and the acceleration
(minus the gradient of -U, i.e. grad U) does not depend on the Earth's
rotation angle: it is evaluated directly from the inertial position.
"""

import numpy as np
from numba import njit
from numba.extending import register_jitable

from ...runtime.jit import kernel

from .earth import J2_EARTH, MU_EARTH, R_J2_REFERENCE


@kernel
def gravity_potential_kernel(x, y, z, mu, j2, r_ref):
    """Gravity potential U [m^2/s^2] (positive convention, g = grad U), eq 4.5 to J2."""
    r2 = x * x + y * y + z * z
    r = np.sqrt(r2)
    s = z / r
    return mu / r * (1.0 - j2 * (r_ref * r_ref / r2) * 0.5 * (3.0 * s * s - 1.0))


@kernel
def gravity_acceleration_kernel(x, y, z, mu, j2, r_ref, out):
    """Write the point-mass + J2 acceleration [m/s^2] at inertial position (x, y, z) into out[0:3].

    g = -mu r / |r|^3 - (3/2) J2 mu R^2 / |r|^5 * [x (1 - 5 z^2/r^2), y (1 - 5 z^2/r^2), z (3 - 5 z^2/r^2)]
    (gradient of eq 4.5 truncated at J2).
    """
    gx, gy, gz = gravity_acceleration_xyz(x, y, z, mu, j2, r_ref)
    out[0] = gx
    out[1] = gy
    out[2] = gz


@register_jitable
def gravity_acceleration_xyz(x, y, z, mu, j2, r_ref):
    """:func:`gravity_acceleration_kernel` as a tuple (gx, gy, gz) [m/s^2], for the allocation-free hot loop."""
    r2 = x * x + y * y + z * z
    r = np.sqrt(r2)
    inv_r3 = 1.0 / (r2 * r)
    zz = z * z / r2
    k = 1.5 * j2 * mu * r_ref * r_ref * inv_r3 / r2
    return (-mu * x * inv_r3 - k * x * (1.0 - 5.0 * zz), -mu * y * inv_r3 - k * y * (1.0 - 5.0 * zz),
            -mu * z * inv_r3 - k * z * (3.0 - 5.0 * zz))


@njit(cache=True)
def _gravity_rows(positions, mu, j2, r_ref):
    out = np.empty_like(positions)
    for i in range(positions.shape[0]):
        gravity_acceleration_kernel(positions[i, 0], positions[i, 1], positions[i, 2], mu, j2, r_ref, out[i])
    return out


def gravity_acceleration(position_I_m, mu=MU_EARTH, j2=J2_EARTH, r_ref=R_J2_REFERENCE):
    """Gravitational acceleration [m/s^2] in the inertial frame for a 3-vector or an N x 3 array of positions [m].

    Set ``j2=0`` for the point-mass field.
    """
    position = np.asarray(position_I_m, dtype=float)
    if position.shape[-1:] != (3,) or position.ndim not in (1, 2):
        raise ValueError(f"position_I_m must be a 3-vector or an N x 3 array, got shape {position.shape}")
    if not np.all(np.isfinite(position)):
        raise ValueError("position_I_m contains NaN or infinite values")
    radius = np.linalg.norm(position, axis=-1)
    if np.any(radius < 1.0e5):
        raise ValueError("position_I_m must be at least 100 km from the Earth's centre (the field is singular at r = 0)")
    rows = np.ascontiguousarray(position.reshape(-1, 3))
    result = _gravity_rows(rows, float(mu), float(j2), float(r_ref))
    return result.reshape(position.shape)


def gravity_potential(position_I_m, mu=MU_EARTH, j2=J2_EARTH, r_ref=R_J2_REFERENCE):
    """Gravity potential U [m^2/s^2] with g = grad U, for a 3-vector or N x 3 positions [m]."""
    position = np.atleast_2d(np.asarray(position_I_m, dtype=float))
    values = np.array([gravity_potential_kernel(p[0], p[1], p[2], mu, j2, r_ref) for p in position])
    return values[0] if np.ndim(position_I_m) == 1 else values
