"""Evaluate ascents on the fast path: one decision vector, or a batch on all cores (the scenario and result
types: simulation.scenario)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import numba
from numba import njit, prange

from ..gnc.decision import Decision
from ..model import budget as B
from ..model.vehicle import model as M
from ..model.vehicle.bundle import new_aero_point
from .fast import LOG_BUDGET, LOG_CMD, LOG_SIZE, LOG_T, LOG_U, LOG_X, MAX_SIZE, simulate_closed_loop
from .scenario import AscentResult, AscentScenario, _result










def evaluate(decision: Decision, scenario: AscentScenario, vehicle, trajectory=False, log_every=10) -> AscentResult:
    """One ascent on the fast path; ``trajectory=True`` adds the decimated trajectory (simulate's columns)."""
    from ..model.flight_state import FC_SIZE, flight_condition
    from .trajectory import command_columns, trajectory_row

    params = scenario.params(vehicle, decision)
    gnc = decision.gnc(scenario.settings)
    n_steps = int(round(scenario.duration_s / scenario.dt_s))
    bias = np.asarray(scenario.actuator_bias, dtype=float)
    x0 = scenario.initial_vector(decision)
    code, steps, x, u, phase, maxima, log, budget = simulate_closed_loop(
        x0, np.zeros(M.U_SIZE), scenario.dt_s, n_steps, 1, params, gnc,
        vehicle.bundle, scenario.limits(), log_every if trajectory else n_steps + 1, bias)
    df = None
    if trajectory:
        rows = []
        env, loads, fc = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(FC_SIZE)
        point = new_aero_point()
        for rec in log:
            t, xs, us, cmd = rec[LOG_T], rec[LOG_X:LOG_U], rec[LOG_U:LOG_CMD], rec[LOG_CMD:LOG_BUDGET]
            M.environment_kernel(xs, params, env)
            M.vehicle_loads(xs, us + bias, env, params, vehicle.bundle, point, loads)
            flight_condition(t, xs, env, loads, params, fc)
            row = trajectory_row(t, xs, fc, us + bias, params[M.P_MU])
            row.update(command_columns(cmd))
            row.update(zip(B.BUDGET_NAMES, map(float, rec[LOG_BUDGET:LOG_SIZE])))
            rows.append(row)
        df = pd.DataFrame(rows)
    return _result(decision, scenario, code, steps, x, maxima, df, budget=budget, x0=x0)


@njit(parallel=True, cache=True)
def _batch(x0s, gncs, params_all, dts, n_steps_all, veh, terms, biases):
    """Ascent i from x0s[i] with its own G&C vector, parameters, step, step count, termination limits and actuator
    bias; the ascents run in parallel (numba prange), each exactly as one ascent alone."""
    n = x0s.shape[0]
    codes = np.zeros(n, dtype=np.int64)
    steps = np.zeros(n, dtype=np.int64)
    finals = np.empty_like(x0s)
    maxima = np.empty((n, MAX_SIZE))
    budgets = np.empty((n, B.B_SIZE))
    for i in prange(n):
        code, st, x, u, phase, mx, log, bud = simulate_closed_loop(
            x0s[i], np.zeros(M.U_SIZE), dts[i], n_steps_all[i], 1, params_all[i], gncs[i], veh, terms[i],
            n_steps_all[i] + 1, biases[i])
        codes[i] = code
        steps[i] = st
        finals[i] = x
        maxima[i] = mx
        budgets[i] = bud
    return codes, steps, finals, maxima, budgets


#: ascents handed to a thread at a time: ascents differ in length by 100x (a failure after 30 s against an
#: ascent to orbit after 2600 s), so the batch is scheduled dynamically, one ascent at a time
BATCH_CHUNK_SIZE = 1


def evaluate_many(cases, vehicle) -> list[AscentResult]:
    """Many ascents, each with its own scenario, on all cores (numba prange): ``cases`` is a sequence of
    (Decision, AscentScenario) pairs (launch times, masses, targets, perturbations and G&C settings may all
    differ). Each result is the one :func:`evaluate` gives for its pair alone, to the bit, whatever the thread
    count (a Monte Carlo over launch times or dispersions is one call)."""
    cases = list(cases)
    if not cases:
        return []
    for k, (decision, scenario) in enumerate(cases):
        if not isinstance(decision, Decision) or not isinstance(scenario, AscentScenario):
            raise TypeError(f"case {k}: expected a (Decision, AscentScenario) pair, got ({type(decision).__name__}, "
                            f"{type(scenario).__name__})")
    x0s = np.array([s.initial_vector(d) for d, s in cases])
    gncs = np.array([d.gnc(s.settings) for d, s in cases])
    params_all = np.array([s.params(vehicle, d) for d, s in cases])
    dts = np.array([s.dt_s for _, s in cases], dtype=float)
    n_steps = np.array([int(round(s.duration_s / s.dt_s)) for _, s in cases], dtype=np.int64)
    terms = np.array([s.limits() for _, s in cases])
    biases = np.array([np.asarray(s.actuator_bias, dtype=float) for _, s in cases])
    with numba.parallel_chunksize(BATCH_CHUNK_SIZE):
        codes, steps, finals, maxima, budgets = _batch(x0s, gncs, params_all, dts, n_steps, vehicle.bundle, terms,
                                                       biases)
    return [_result(d, s, codes[i], steps[i], finals[i], maxima[i], budget=budgets[i], x0=x0s[i])
            for i, (d, s) in enumerate(cases)]


def evaluate_batch(decisions, scenario: AscentScenario, vehicle, lateral=False) -> list[AscentResult]:
    """Many ascents of one scenario in parallel on all cores (:func:`evaluate_many`); the results do not depend
    on the thread count.

    ``decisions``: an (N, n) array of decision vectors (decision.py layout) or a list of Decision.
    """
    if isinstance(decisions, np.ndarray) or (len(decisions) and not isinstance(decisions[0], Decision)):
        decisions = [Decision.from_vector(v, lateral=lateral) for v in np.atleast_2d(np.asarray(decisions, float))]
    return evaluate_many([(d, scenario) for d in decisions], vehicle)
