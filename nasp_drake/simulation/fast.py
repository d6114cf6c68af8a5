"""The fast path: the plant kernels in one compiled classical RK4 loop.

Same kernels, same order as the Drake Diagram (environment from the stage state, then the plant
derivative with the held actuators), same termination kernel after each step. The closed-loop
version adds the guidance, trim and control kernels at each step start (issue 6); this module
holds the shared RK4 step and the open-loop propagation used by the coast and glide scenarios.
"""

import numpy as np
from numba import njit

from ..gnc import config as C
from ..gnc.chain import gnc_update, phase_for
from ..vehicle import model as M
from .termination import RUNNING, termination_code


@njit(cache=True)
def state_derivative(x, u, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, out):
    """f(x, u): environment kernel at x, then the plant derivative (the Diagram's order)."""
    M.environment_kernel(x, params, env)
    M.plant_derivatives(x, u, env, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, loads, out)


@njit(cache=True)
def rk4_step(x, u, dt, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, work, x_new):
    """One classical RK4 step of the plant with the actuators u held; work is a (5, 14) scratch array."""
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    n = x.shape[0]
    state_derivative(x, u, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, k1)
    for i in range(n):
        xs[i] = x[i] + 0.5 * dt * k1[i]
    state_derivative(xs, u, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, k2)
    for i in range(n):
        xs[i] = x[i] + 0.5 * dt * k2[i]
    state_derivative(xs, u, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, k3)
    for i in range(n):
        xs[i] = x[i] + dt * k3[i]
    state_derivative(xs, u, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, k4)
    for i in range(n):
        x_new[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def propagate_open_loop(x0, u, dt, n_steps, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table,
                        termination_limits, log_every):
    """Propagate with constant actuators; returns (code, steps, final state, log[t, x...]) (log every N steps)."""
    x = x0.copy()
    x_new = np.empty_like(x)
    env = np.empty(M.E_SIZE)
    loads = np.empty(M.L_SIZE)
    work = np.empty((5, x.shape[0]))
    n_log = n_steps // log_every + 2
    log = np.empty((n_log, 1 + x.shape[0]))
    log[0, 0] = 0.0
    log[0, 1:] = x
    k_log = 1
    code = RUNNING
    steps = 0
    for i in range(n_steps):
        rk4_step(x, u, dt, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, work, x_new)
        x[:] = x_new
        steps += 1
        t = steps * dt
        M.environment_kernel(x, params, env)
        M.vehicle_loads(x, u, env, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, loads)
        code = termination_code(t, x, env[M.E_ALTITUDE], loads[M.L_ALPHA], termination_limits)
        if code != RUNNING or steps % log_every == 0:
            log[k_log, 0] = t
            log[k_log, 1:] = x
            k_log += 1
        if code != RUNNING:
            break
    return code, steps, x, log[:k_log]


@njit(cache=True)
def simulate_closed_loop(x0, u0, dt, n_steps, steps_per_update, params, gnc, meta, axes, limits, values, aero_tid,
                         prop_tid, mass_table, gtid, termination_limits, log_every, actuator_bias):
    """Closed-loop ascent: at each update instant the G&C chain (gnc.chain.gnc_update), then RK4 steps.

    The plant sees the held commands plus ``actuator_bias`` (9; sensitivity studies), the G&C its
    own commands. Returns (code, steps, x, u, phase, maxima[q, heat flux, |axial load|], log) with
    log rows [t, x(14), u(9, commanded), cmd(C_SIZE)] every ``log_every`` steps and at the end.
    """
    x = x0.copy()
    u = u0.copy()
    u_applied = u + actuator_bias
    u_new = np.empty_like(u)
    x_new = np.empty_like(x)
    env = np.empty(M.E_SIZE)
    loads = np.empty(M.L_SIZE)
    work = np.empty((5, x.shape[0]))
    cmd = np.zeros(C.C_SIZE)
    width = 1 + x.shape[0] + u.shape[0] + C.C_SIZE
    log = np.empty((n_steps // log_every + 2, width))
    maxima = np.zeros(3)
    phase = C.PHASE_ASCENT
    code = RUNNING
    steps = 0
    k_log = 0
    t = 0.0
    for i in range(n_steps):
        if i % steps_per_update == 0:
            M.environment_kernel(x, params, env)
            phase = phase_for(phase, env[M.E_ALTITUDE], gnc, np.sqrt(x[3] ** 2 + x[4] ** 2 + x[5] ** 2))
            gnc_update(t, x, u, phase, params, gnc, meta, axes, limits, values, aero_tid, prop_tid, mass_table, gtid,
                       u_new, cmd)
            u[:] = u_new
            for k in range(u.shape[0]):
                u_applied[k] = u[k] + actuator_bias[k]
        if i == 0:
            _log_row(log, k_log, t, x, u, cmd)
            k_log += 1
        rk4_step(x, u_applied, dt, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, work,
                 x_new)
        x[:] = x_new
        steps += 1
        t = steps * dt
        M.environment_kernel(x, params, env)
        M.vehicle_loads(x, u_applied, env, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, loads)
        maxima[0] = max(maxima[0], loads[M.L_DYNAMIC_PRESSURE])
        maxima[1] = max(maxima[1], loads[M.L_HEAT_FLUX])
        maxima[2] = max(maxima[2], abs(loads[M.L_AXIAL_LOAD]))
        code = termination_code(t, x, env[M.E_ALTITUDE], loads[M.L_ALPHA], termination_limits)
        if code != RUNNING or steps % log_every == 0:
            _log_row(log, k_log, t, x, u, cmd)
            k_log += 1
        if code != RUNNING:
            break
    return code, steps, x, u, phase, maxima, log[:k_log]


@njit(cache=True)
def _log_row(log, k, t, x, u, cmd):
    log[k, 0] = t
    n, m = x.shape[0], u.shape[0]
    log[k, 1:1 + n] = x
    log[k, 1 + n:1 + n + m] = u
    log[k, 1 + n + m:] = cmd
