"""The fast path: the plant kernels in one compiled classical RK4 loop.

Same kernels, same order as the Drake Diagram (environment from the stage state, then the plant
derivative with the held actuators), same termination kernel after each step; the closed loop
runs the G&C chain (gnc.chain.gnc_update) at each update instant. The vehicle is one bundle
(vehicle.bundle.VehicleBundle) and all scratch is allocated once per run (:class:`StepScratch`,
chain.Evaluation): the per-step kernels allocate nothing.

Log rows (``LOG_*`` layout): time, state (model.X_*), held actuator commands (model.U_*), G&C
commands (layout.C_*), the delta-V budget so far (budget.B_*).

The delta-V budget (nasp_drake.model.budget, thesis eqs 8.3-8.8) is integrated with the state: its rates
are evaluated at the four RK4 stages from the same loads and combined with the same weights, as
the Drake path integrates them with a Drake Integrator fed by the plant's delta_v_budget_rates port.
"""

from typing import NamedTuple

import math

import numpy as np
from numba import njit
from numba.extending import overload

from ..runtime.jit import copy_into, copy_into_row, entry_kernel, flat_kernel, kernel

from ..model import budget as B
from ..gnc import layout as C
from ..gnc.chain import (blend_commands, energy_pull_up_phase, gnc_update, new_evaluation, phase_for,
                         phase_switch_share)
from ..model.vehicle import bundle as V
from ..model.vehicle import model as M
from .integrator import rk4_combine, rk4_stage_state
from ..outcome.termination import CANNOT_REACH_TARGET, RUNNING, termination_code

# log row layout
LOG_T = 0
LOG_X = 1
LOG_U = LOG_X + M.X_SIZE
LOG_CMD = LOG_U + M.U_SIZE
LOG_BUDGET = LOG_CMD + C.C_SIZE
LOG_SIZE = LOG_BUDGET + B.B_SIZE
#: open-loop log rows: time and state
OPEN_LOOP_LOG_SIZE = LOG_U

# maxima vector layout
MAX_DYNAMIC_PRESSURE, MAX_HEAT_FLUX, MAX_AXIAL_LOAD, MAX_SIZE = range(4)


class StepScratch(NamedTuple):
    """Work arrays of the RK4 step (allocated once per run)."""

    k: np.ndarray  # (4, X_SIZE) stage derivatives
    xs: np.ndarray  # (X_SIZE) stage state
    env: np.ndarray  # (E_SIZE)
    loads: np.ndarray  # (L_SIZE)
    point: V.AeroPoint
    kb: np.ndarray  # (4, B_SIZE) stage rates of the delta-V budget


class LoopScratch(NamedTuple):
    """Work arrays of a closed-loop run (allocated once by :func:`simulate_closed_loop`)."""

    u_applied: np.ndarray  # (U_SIZE) held commands plus the actuator bias: what the plant sees
    u_new: np.ndarray  # (U_SIZE) the G&C chain's new commands at an update instant
    x_new: np.ndarray  # (X_SIZE) the RK4 step's new state
    step: StepScratch  # the RK4 step's work arrays
    evaluation: object  # gnc.chain.Evaluation: the model evaluation the G&C chain and the post-step check share
    commands: np.ndarray  # (gnc.layout C_SIZE) the G&C commands of the last update


class LoopRecord(NamedTuple):
    """What a run writes as it goes (its caller reads them afterwards)."""

    log: np.ndarray  # (rows, LOG_SIZE) logged rows (LOG_* layout)
    maxima: np.ndarray  # (MAX_SIZE) running maxima of the Table 8.6 quantities
    budget: np.ndarray  # (budget.B_SIZE) delta-V budget integrals (thesis section 8.4)


@njit(cache=True)
def new_step_scratch():
    return StepScratch(np.zeros((4, M.X_SIZE)), np.zeros(M.X_SIZE), np.zeros(M.E_SIZE), np.zeros(M.L_SIZE),
                       V.new_aero_point_kernel(), np.zeros((4, B.B_SIZE)))


@kernel
def state_derivative(x, u, params, veh, env, point, loads, out):
    """f(x, u): environment kernel at x, then the plant derivative (the Diagram's order)."""
    M.environment_kernel(x, params, env)
    M.plant_derivatives(x, u, env, params, veh, point, loads, out)


@flat_kernel
def rk4_step(x, u, dt, params, veh, work, x_new, budget, env_x, point_x, loads_x):
    """One classical RK4 step of the plant with the actuators u held (work: a StepScratch); the delta-V
    budget integrals ``budget`` (budget.B_*) advance with the same stages and weights.

    ``env_x``, ``point_x`` and ``loads_x`` hold an evaluation of the model at x with any actuators (the
    post-step evaluation of the last step, or the G&C chain's): the first stage takes the environment and
    the air data from it (the same arithmetic on the same state) and leaves its own loads there."""
    k1, k2, k3, k4, xs = work.k[0], work.k[1], work.k[2], work.k[3], work.xs
    env, point, loads, kb = work.env, work.point, work.loads, work.kb
    omega = params[M.P_OMEGA_EARTH]
    M.plant_derivatives_at_air_data(x, u, env_x, params, veh, point_x, loads_x, k1)
    B.budget_rates(x, env_x, loads_x, omega, kb[0])
    rk4_stage_state(x, k1, 0.5 * dt, xs)
    state_derivative(xs, u, params, veh, env, point, loads, k2)
    B.budget_rates(xs, env, loads, omega, kb[1])
    rk4_stage_state(x, k2, 0.5 * dt, xs)
    state_derivative(xs, u, params, veh, env, point, loads, k3)
    B.budget_rates(xs, env, loads, omega, kb[2])
    rk4_stage_state(x, k3, dt, xs)
    state_derivative(xs, u, params, veh, env, point, loads, k4)
    B.budget_rates(xs, env, loads, omega, kb[3])
    rk4_combine(x, k1, k2, k3, k4, dt, x_new)
    rk4_combine(budget, kb[0], kb[1], kb[2], kb[3], dt, budget)  # elementwise: in place is safe


@entry_kernel
def plant_step(x, u, t_new, dt, params, veh, work, x_new, env, point, loads, budget, termination_limits):
    """One step of the plant: RK4 with the actuators u held (x advanced in place, the delta-V budget with it), then
    the post-step evaluation at the new state (environment and loads into env/loads, the table point located)
    and its termination check at t_new; returns the termination code. The loops of both simulators and the
    benchmark's plant floor step the plant through this one kernel.

    On entry env, point and loads hold an evaluation of the model at x with any actuators (the last step's
    post-step evaluation, the G&C chain's, or :func:`evaluate_at`'s before the first step): the first RK4
    stage reuses its environment and air data."""
    rk4_step(x, u, dt, params, veh, work, x_new, budget, env, point, loads)
    copy_into(x, x_new)
    M.environment_kernel(x, params, env)
    M.vehicle_loads(x, u, env, params, veh, point, loads)
    return termination_code(t_new, x, env[M.E_ALTITUDE], loads[M.L_ALPHA], termination_limits)


@kernel
def evaluate_at(x, u, params, veh, env, point, loads):
    """The model at (x, u) into env, point and loads: what :func:`plant_step` expects there before a first step."""
    M.environment_kernel(x, params, env)
    M.vehicle_loads(x, u, env, params, veh, point, loads)


@njit(cache=True)
def propagate_open_loop(x0, u, dt, n_steps, params, veh, termination_limits, log_every):
    """Propagate with constant actuators; returns (code, steps, final state, log[t, x...]) (log every N steps)."""
    x = x0.copy()
    n_log = n_steps // log_every + 2
    log = np.empty((n_log, OPEN_LOOP_LOG_SIZE))
    scratch = LoopScratch(u.copy(), np.empty_like(u), np.empty_like(x), new_step_scratch(), new_evaluation(),
                          np.zeros(C.C_SIZE))
    code, steps, k_log = _open_loop_steps(x, u, dt, n_steps, params, veh, termination_limits, log_every, scratch,
                                          LoopRecord(log, np.zeros(MAX_SIZE), np.zeros(B.B_SIZE)))
    return code, steps, x, log[:k_log]


@entry_kernel
def _open_loop_steps(x, u, dt, n_steps, params, veh, termination_limits, log_every, scratch, record):
    """The loop of :func:`propagate_open_loop` (x advanced in place, ``record.log`` written; ``scratch`` a
    LoopScratch, of which the open loop uses the step's and the evaluation's arrays); (code, steps, log rows)."""
    work, x_new, ev, log, budget = scratch.step, scratch.x_new, scratch.evaluation, record.log, record.budget
    env, loads, point = ev.env, ev.loads, ev.point
    log[0, LOG_T] = 0.0
    copy_into_row(log, np.intp(0), np.intp(LOG_X), x)
    k_log = np.intp(1)
    code = RUNNING
    steps = 0
    evaluate_at(x, u, params, veh, env, point, loads)
    for i in range(n_steps):
        steps += 1
        t = steps * dt
        # budget: integrated along, not returned
        code = plant_step(x, u, t, dt, params, veh, work, x_new, env, point, loads, budget, termination_limits)
        if code != RUNNING or steps % log_every == 0:
            log[k_log, LOG_T] = t
            copy_into_row(log, k_log, np.intp(LOG_X), x)
            k_log += 1
        if code != RUNNING:
            break
    return code, steps, k_log


def simulate_closed_loop(x0, u0, dt, n_steps, steps_per_update, params, gnc, veh, termination_limits, log_every,
                         actuator_bias):
    """Closed-loop ascent: at each update instant the G&C chain (gnc.chain.gnc_update), then RK4 steps.

    The plant sees the held commands plus ``actuator_bias`` (9; sensitivity studies), the G&C its
    own commands. Returns (code, steps, x, u, phase, maxima (MAX_*), log, budget) with log rows
    (LOG_*) every ``log_every`` steps and at the end, and the delta-V budget integrals (budget.B_*).

    Evaluation reuse: without actuator bias the post-step evaluation (environment, loads and table
    point at the new state and the held commands, needed for the termination check) is the first
    evaluation of the next G&C instant, which then only adds the flight state.

    This function allocates the run's arrays (state, commands, log, scratch); the steps run in
    :func:`closed_loop_steps`, compiled without reference counting (nasp_drake.runtime.jit). Called from
    Python it allocates with numpy and calls the compiled loop directly; called from a compiled function
    (the batch) it is the compiled :func:`_simulate_closed_loop_jit` (the same allocations and the same
    loop), so that a single ascent does not compile, and optimise again, a copy of the whole loop.
    """
    # the same body as the compiled callers', run here in Python (numpy allocations, the compiled loop)
    return _simulate_closed_loop_jit(np.asarray(x0, dtype=np.float64), np.asarray(u0, dtype=np.float64), dt,
                                     n_steps, steps_per_update, params, gnc, veh, termination_limits, log_every,
                                     actuator_bias)


def _simulate_closed_loop_jit(x0, u0, dt, n_steps, steps_per_update, params, gnc, veh, termination_limits, log_every,
                              actuator_bias):
    """:func:`simulate_closed_loop` for compiled callers (its overload)."""
    x = x0.copy()
    u = u0.copy()
    log = np.empty((n_steps // log_every + 2, LOG_SIZE))
    maxima = np.zeros(MAX_SIZE)
    budget = np.zeros(B.B_SIZE)
    scratch = LoopScratch(u + actuator_bias, np.empty_like(u), np.empty_like(x), new_step_scratch(), new_evaluation(),
                          np.zeros(C.C_SIZE))
    code, steps, phase, k_log = closed_loop_steps(x, u, dt, n_steps, steps_per_update, params, gnc, veh,
                                                  termination_limits, log_every, actuator_bias, scratch,
                                                  LoopRecord(log, maxima, budget))
    return code, steps, x, u, phase, maxima, log[:k_log], budget


@overload(simulate_closed_loop, jit_options={"cache": True})
def _simulate_closed_loop_overload(x0, u0, dt, n_steps, steps_per_update, params, gnc, veh, termination_limits,
                                   log_every, actuator_bias):
    return _simulate_closed_loop_jit


@entry_kernel
def closed_loop_steps(x, u, dt, n_steps, steps_per_update, params, gnc, veh, termination_limits, log_every,
                      actuator_bias, scratch, record):
    """The loop of :func:`simulate_closed_loop`: x and u advance in place, ``record`` (a LoopRecord) is written,
    ``scratch`` (a LoopScratch) is its work space. Returns (termination code, steps, phase, log rows written).
    """
    u_applied, u_new, x_new, work, ev, cmd = (scratch.u_applied, scratch.u_new, scratch.x_new, scratch.step,
                                              scratch.evaluation, scratch.commands)
    log, maxima, budget = record.log, record.maxima, record.budget
    unbiased = True
    for k in range(actuator_bias.shape[0]):
        if actuator_bias[k] != 0.0:
            unbiased = False
    env, loads, point = ev.env, ev.loads, ev.point
    phase = C.PHASE_ASCENT
    code = RUNNING
    steps = 0
    k_log = np.intp(0)  # typed, not Literal[int](0): one compiled _log_row
    t = 0.0
    energy_rule = gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST and gnc[C.G_PULL_UP_RULE] == C.RULE_ENERGY
    mark_time, mark_deficit = -1.0, 0.0  # robust law 14's progress check (chain.energy_pull_up_phase)
    not_evaluated = np.bool_(False)  # typed bool, not Literal[bool]: one compiled gnc_update (see its second call)
    for i in range(n_steps):
        if i % steps_per_update == 0:
            # ev holds the post-step evaluation at (x, u_applied): the instant's own when u_applied == u. Either way
            # ev is an evaluation at x when plant_step begins (its first RK4 stage reuses the state's part)
            evaluated = unbiased and i > 0
            if not evaluated:
                M.environment_kernel(x, params, env)
            if energy_rule:
                phase, mark_time, mark_deficit = energy_pull_up_phase(phase, t, x, env, params, gnc, mark_time,
                                                                      mark_deficit)
                if phase == C.PHASE_ABANDONED:  # robust law 14: the pull-up speed is out of reach
                    code = CANNOT_REACH_TARGET
                    if i > 0:
                        _log_row(log, k_log, t, x, u, cmd, budget)
                        k_log += 1
                    break
            else:
                phase = phase_for(phase, env[M.E_ALTITUDE], gnc, math.sqrt(
                    x[M.X_VELOCITY] ** 2 + x[M.X_VELOCITY + 1] ** 2 + x[M.X_VELOCITY + 2] ** 2))
            gnc_update(t, x, u, phase, params, gnc, veh, ev, evaluated, u_new, cmd)
            share = phase_switch_share(t, x, u, phase, params, gnc, veh, ev)
            if share > 0.0:  # robust law 16: the next phase begins inside the coming period
                # chain.blend_next_phase's two calls, here: a second caller of gnc_update would compile it again.
                # not_evaluated, not the constant False: numba compiles a call with a constant argument as a
                # specialisation of its own (Literal[bool]), a second copy of the whole chain (docs/speed.md)
                gnc_update(t, x, u, phase + 1, params, gnc, veh, ev, not_evaluated, ev.u_c, ev.c_c)
                blend_commands(share, phase + 1, ev.u_c, u_new)
            copy_into(u, u_new)
            for k in range(u.shape[0]):
                u_applied[k] = u[k] + actuator_bias[k]
        if i == 0:
            _log_row(log, k_log, t, x, u, cmd, budget)
            k_log += 1
        steps += 1
        t = steps * dt
        code = plant_step(x, u_applied, t, dt, params, veh, work, x_new, env, point, loads, budget,
                          termination_limits)
        maxima[MAX_DYNAMIC_PRESSURE] = max(maxima[MAX_DYNAMIC_PRESSURE], loads[M.L_DYNAMIC_PRESSURE])
        maxima[MAX_HEAT_FLUX] = max(maxima[MAX_HEAT_FLUX], loads[M.L_HEAT_FLUX])
        maxima[MAX_AXIAL_LOAD] = max(maxima[MAX_AXIAL_LOAD], abs(loads[M.L_AXIAL_LOAD]))
        if code != RUNNING or steps % log_every == 0:
            _log_row(log, k_log, t, x, u, cmd, budget)
            k_log += 1
        if code != RUNNING:
            break
    return code, steps, phase, k_log


@kernel
def _log_row(log, k, t, x, u, cmd, budget):
    log[k, LOG_T] = t
    # the offsets as typed integers, not Literal[int]: numba compiles a call with a constant argument as a
    # specialisation of its own (docs/speed.md, "The first run"); one compiled copy_into_row serves all four
    copy_into_row(log, k, np.intp(LOG_X), x)
    copy_into_row(log, k, np.intp(LOG_U), u)
    copy_into_row(log, k, np.intp(LOG_CMD), cmd)
    copy_into_row(log, k, np.intp(LOG_BUDGET), budget)
