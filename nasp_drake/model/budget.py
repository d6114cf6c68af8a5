"""Delta-V budget of an ascent (thesis section 8.4, eqs 8.3-8.8), as rates integrated with the flight.

The budget splits the speed the vehicle gains into what the engine gives (ideal) and what drag,
gravity and the misalignment of the thrust with the velocity take away. Its terms are rates
(:func:`budget_rates`, per unit time) that both simulation paths integrate together with the
14 plant states, with the same RK4 weights, so the integrals are exact to the integrator's
accuracy and the budget closes.

Two frames, both exact:

- **Ground (air-relative) frame, the thesis's.** Drag is defined along the air-relative velocity,
  and the air is at rest in the rotating Earth frame, so the natural speed is the ground speed
  V_G. In the rotating frame d|v_G|/dt = (F/m + g) . u_G - (omega x (omega x r)) . u_G (the
  Coriolis acceleration is normal to v_G and does no work). So

      V_G(t_f) = V_G(0) + ideal - thrust_loss - drag - gravity + rotation

  with ideal = int T/m dt, thrust_loss = int (T - F_T . u_G)/m dt (= int (T/m)(1 - cos(alpha +
  eps_T)) dt at zero sideslip), drag = int D/m dt (eq 8.3 per unit mass: lift and side force
  are normal to the air velocity), gravity = -int g . u_G dt (= int g sin(gamma) dt for radial
  gravity, eq 8.4 with the local g, J2 included), and rotation, the centrifugal term the
  thesis's list leaves out (tens of m/s on a north-east ascent: it is what keeps the thesis's
  Table 8.16 from closing exactly). The initial speed that closes this budget is the ground
  speed (170 m/s, Table 5.12: thesis Delta V_initial).
- **Inertial frame.** d|v_I|/dt = (F/m + g) . u_I exactly, so V_I(t_f) = V_I(0) + ideal -
  thrust_loss_I - drag_I - gravity_I. Here "drag" is the aerodynamic force along the inertial
  velocity (drag plus the small projection of lift, as the two velocities differ by the Earth's
  rotation), and the initial speed that closes it is the inertial one (ground speed plus the
  surface speed of the launch site along the heading).

The thrust loss as printed (eq 8.5, int (T/m) sin(alpha + eps_T) dt) is the thrust *normal* to
the velocity: it is not a loss of speed but the part of the thrust that turns the velocity (or
carries weight). The speed lost by a misaligned thrust is int (T/m)(1 - cos(alpha + eps_T)) dt,
which is second order in the angle and smaller for small angles; the printed term is kept as
``thrust_loss_printed`` for comparison with thesis Table 8.16 only and does not enter a closing
budget. Likewise ``gravity_printed`` is eq 8.4 as printed, with g0 instead of the local g.
Eq 8.6 (ideal: int Isp g0 ln(M0 / (M0 - mdot)) dt) is dimensionally a typo: the ideal speed
change is int T/m dt = int Isp g0 mdot/m dt, which equals Isp g0 ln(m0/m_f) at constant Isp.

The circularisation burn (eqs 5.22-5.23) adds its Delta V along the inertial velocity after the
flight; :func:`budget_summary` adds it to both budgets and compares each with the speed after
the burn.
"""

from __future__ import annotations

import math

import numpy as np

from ..runtime.jit import kernel

from .environment.earth import G0
from .vehicle import model as M

(B_IDEAL, B_THRUST_LOSS, B_DRAG, B_GRAVITY, B_ROTATION, B_THRUST_LOSS_INERTIAL, B_DRAG_INERTIAL,
 B_GRAVITY_INERTIAL, B_THRUST_LOSS_PRINTED, B_GRAVITY_PRINTED, B_SIZE) = range(11)
#: column names of the integrated budget terms [m/s] (trajectory.csv, summary.json)
BUDGET_NAMES = ("dv_ideal_ms", "dv_thrust_loss_ms", "dv_drag_ms", "dv_gravity_ms", "dv_rotation_ms",
                "dv_thrust_loss_inertial_ms", "dv_drag_inertial_ms", "dv_gravity_inertial_ms",
                "dv_thrust_loss_printed_ms", "dv_gravity_printed_ms")
assert len(BUDGET_NAMES) == B_SIZE

#: below this speed the direction of the velocity is undefined; the direction terms are set to zero
MIN_SPEED = 1.0


@kernel
def budget_rates(state, env, loads, omega_earth, out):
    """Rates [m/s^2] of the budget terms (``B_*`` layout) at one state, from the plant's loads and environment.

    ``loads`` is the model.L_* vector of the same evaluation (forces in body axes), ``env`` the
    model.E_* vector (J2 gravity in I).
    """
    mass = state[M.X_MASS]
    # C_I_B as nine floats (no allocation: this runs at every RK4 stage)
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = M.quaternion_matrix(
        state[M.X_QUAT], state[M.X_QUAT + 1], state[M.X_QUAT + 2], state[M.X_QUAT + 3])
    fa_b0, fa_b1, fa_b2 = loads[M.L_F_AERO], loads[M.L_F_AERO + 1], loads[M.L_F_AERO + 2]
    ft_b0, ft_b1, ft_b2 = loads[M.L_F_THRUST], loads[M.L_F_THRUST + 1], loads[M.L_F_THRUST + 2]
    fa0 = c00 * fa_b0 + c01 * fa_b1 + c02 * fa_b2
    fa1 = c10 * fa_b0 + c11 * fa_b1 + c12 * fa_b2
    fa2 = c20 * fa_b0 + c21 * fa_b1 + c22 * fa_b2
    ft0 = c00 * ft_b0 + c01 * ft_b1 + c02 * ft_b2
    ft1 = c10 * ft_b0 + c11 * ft_b1 + c12 * ft_b2
    ft2 = c20 * ft_b0 + c21 * ft_b1 + c22 * ft_b2
    g0_, g1_, g2_ = env[M.E_GRAVITY], env[M.E_GRAVITY + 1], env[M.E_GRAVITY + 2]
    rx, ry, rz = state[M.X_POSITION], state[M.X_POSITION + 1], state[M.X_POSITION + 2]
    vx, vy, vz = state[M.X_VELOCITY], state[M.X_VELOCITY + 1], state[M.X_VELOCITY + 2]
    thrust = loads[M.L_THRUST]
    out[B_IDEAL] = thrust / mass

    # ground (air-relative) velocity: v_I - omega x r
    gx, gy, gz = vx + omega_earth * ry, vy - omega_earth * rx, vz
    speed_g = math.sqrt(gx * gx + gy * gy + gz * gz)
    if speed_g > MIN_SPEED:
        ux, uy, uz = gx / speed_g, gy / speed_g, gz / speed_g
        out[B_THRUST_LOSS] = (thrust - (ft0 * ux + ft1 * uy + ft2 * uz)) / mass
        out[B_DRAG] = -(fa0 * ux + fa1 * uy + fa2 * uz) / mass
        out[B_GRAVITY] = -(g0_ * ux + g1_ * uy + g2_ * uz)
        # centrifugal acceleration -omega x (omega x r) = omega^2 [x, y, 0]
        w2 = omega_earth * omega_earth
        out[B_ROTATION] = w2 * (rx * ux + ry * uy)
        radius = math.sqrt(rx * rx + ry * ry + rz * rz)
        sin_gamma = (rx * ux + ry * uy + rz * uz) / radius
        out[B_GRAVITY_PRINTED] = G0 * sin_gamma
        # eq 8.5 as printed: the thrust normal to the velocity, |F_T x u_G| = T sin(alpha + eps_T)
        nx = ft1 * uz - ft2 * uy
        ny = ft2 * ux - ft0 * uz
        nz = ft0 * uy - ft1 * ux
        out[B_THRUST_LOSS_PRINTED] = math.sqrt(nx * nx + ny * ny + nz * nz) / mass
    else:
        # at rest relative to the air the direction is undefined; the vehicle starts at 170 m/s
        out[B_THRUST_LOSS] = 0.0
        out[B_DRAG] = 0.0
        out[B_GRAVITY] = 0.0
        out[B_ROTATION] = 0.0
        out[B_GRAVITY_PRINTED] = 0.0
        out[B_THRUST_LOSS_PRINTED] = 0.0

    speed_i = math.sqrt(vx * vx + vy * vy + vz * vz)
    if speed_i > MIN_SPEED:
        ux, uy, uz = vx / speed_i, vy / speed_i, vz / speed_i
        out[B_THRUST_LOSS_INERTIAL] = (thrust - (ft0 * ux + ft1 * uy + ft2 * uz)) / mass
        out[B_DRAG_INERTIAL] = -(fa0 * ux + fa1 * uy + fa2 * uz) / mass
        out[B_GRAVITY_INERTIAL] = -(g0_ * ux + g1_ * uy + g2_ * uz)
    else:
        out[B_THRUST_LOSS_INERTIAL] = 0.0
        out[B_DRAG_INERTIAL] = 0.0
        out[B_GRAVITY_INERTIAL] = 0.0


def ground_speed(state, omega_earth) -> float:
    """|v_I - omega x r| of a 14-state vector [m/s]."""
    r, v = np.asarray(state[M.X_POSITION:M.X_POSITION + 3]), np.asarray(state[M.X_VELOCITY:M.X_VELOCITY + 3])
    return float(np.linalg.norm(v - np.cross([0.0, 0.0, omega_earth], r)))


def budget_summary(integrals, initial_state, final_state, omega_earth, circularisation_delta_v=0.0,
                   velocity_after_circularisation=None, insertion_speed_gain=None) -> dict:
    """The budget table of one ascent (thesis Table 8.16 and the closing budgets), all in m/s.

    ``integrals``: the B_* integrals at the end of the flight; ``circularisation_delta_v``: the
    applied burn (eqs 5.22-5.23, signed: negative brakes); ``velocity_after_circularisation``:
    the inertial velocity after it (default: the final velocity). The thesis's burn is along the inertial
    velocity, so it adds exactly its size to the inertial speed (the default of ``insertion_speed_gain``);
    the true insertion (outcome.insertion) also turns the velocity horizontal, so its speed gain is
    |v_after| - |v_final|, less than its size: the difference is its steering loss
    (``dv_insertion_steering_loss_ms``). The ground speed after the burn is computed from the velocity.
    """
    b = np.asarray(integrals, dtype=float)
    x0 = np.asarray(initial_state, dtype=float)
    xf = np.asarray(final_state, dtype=float)
    v_after = (xf[M.X_VELOCITY:M.X_VELOCITY + 3] if velocity_after_circularisation is None
               else np.asarray(velocity_after_circularisation, dtype=float))
    x_after = xf.copy()
    x_after[M.X_VELOCITY:M.X_VELOCITY + 3] = v_after
    v_g0, v_gf = ground_speed(x0, omega_earth), ground_speed(xf, omega_earth)
    v_g_after = ground_speed(x_after, omega_earth)
    v_i0 = float(np.linalg.norm(x0[M.X_VELOCITY:M.X_VELOCITY + 3]))
    v_i_after = float(np.linalg.norm(v_after))
    out = {name: float(b[k]) for k, name in enumerate(BUDGET_NAMES)}
    out["dv_circularisation_ms"] = float(circularisation_delta_v)
    out["dv_initial_ground_ms"] = v_g0
    out["dv_initial_inertial_ms"] = v_i0
    # the burn changes the inertial speed by its size; its effect on the ground speed is what it does to |v - w x r|
    burn_ground = v_g_after - v_gf
    total_ground = (v_g0 + b[B_IDEAL] - b[B_THRUST_LOSS] - b[B_DRAG] - b[B_GRAVITY] + b[B_ROTATION] + burn_ground)
    gain = circularisation_delta_v if insertion_speed_gain is None else float(insertion_speed_gain)
    out["dv_insertion_steering_loss_ms"] = float(abs(circularisation_delta_v) - abs(gain))
    total_inertial = (v_i0 + b[B_IDEAL] - b[B_THRUST_LOSS_INERTIAL] - b[B_DRAG_INERTIAL] - b[B_GRAVITY_INERTIAL]
                      + gain)
    # thesis eq 8.8 with its own terms: ideal + circ + initial - drag - gravity - thrust (printed)
    total_thesis = (b[B_IDEAL] + circularisation_delta_v + v_g0 - b[B_DRAG] - b[B_GRAVITY_PRINTED]
                    - b[B_THRUST_LOSS_PRINTED])
    out.update(
        dv_total_ground_ms=float(total_ground), final_ground_speed_ms=v_g_after,
        closure_ground_rel=float((total_ground - v_g_after) / v_g_after) if v_g_after > 0 else float("nan"),
        dv_total_inertial_ms=float(total_inertial), final_inertial_speed_ms=v_i_after,
        closure_inertial_rel=float((total_inertial - v_i_after) / v_i_after) if v_i_after > 0 else float("nan"),
        dv_total_thesis_eq_8_8_ms=float(total_thesis),
    )
    return out
