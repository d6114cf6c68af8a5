"""Local optimisation of an ascent on the smooth problem: the most payload to the exact target orbit within the
node and inclination tolerances, off the apogee cliff and within the Table 8.6 limits.

The penalised objectives (f1, f2) of eq 5.14 are flat where an ascent fails and jump where it starts or stops
reaching 120 km; no local method can work on them. The smooth problem uses what every flown ascent reports
(``AscentResult.outcome_row``):

- **objective**: the exact-orbit payload [kg] (the payload after the insertion burn less the propellant a 450 s
  burn spends to turn the plane onto the target plane; thesis eqs 8.9-8.10 for both angles). It is continuous
  in the decision wherever the ascent reaches 120 km, and it already prices the node error (about 1.2 t/deg at
  7.5 km/s), so the optimum sits near zero node error without a constraint pulling it there;
- **constraints** (``c >= 0`` met, each scaled to be of order one where it matters):
  ``1 - |node error| / node tolerance``, ``1 - |inclination error| / inclination tolerance``,
  ``(apogee margin - guard) / 10 km`` (the apogee at the 120 km crossing above the target by at least
  ``apogee_guard_km``: the guard keeps the optimum off the cliff where the ascent stops reaching 120 km, at about
  4 kg per km), and for each Table 8.6 limit ``(1.02 limit - maximum) / (0.02 limit)`` (the strict failure
  rule's 2 %, so 1 at the limit itself and 0 where the rule fails the ascent).

Every method works in the unit box of the run's bounds and flies through one :class:`Flyer`: points are flown
in batches on all cores (fast path), every flown point is kept (and, with a memo, written as it finishes, so an
interrupted search flies only what it had not), and a budget of ascents stops the search. The methods:

- ``cmaes``: CMA-ES (the ``cma`` package, Hansen's reference implementation), sigma0 a fraction of the box,
  on the penalised merit (:func:`merit`); a population of 16 is one batch on both cores;
- ``slsqp``: scipy's SLSQP with forward-difference gradients of objective and constraints, the n + 1 points of a
  gradient flown as one batch;
- ``cobyqa``: scipy's COBYQA (derivative-free, quadratic models, constraints handled), one ascent at a time;
- ``compass``: the coordinate compass search of the refinement, on the merit, 2n neighbours a batch;
- ``slsqp+compass``: SLSQP, then, when it stops (converged, or stalled on the objective's small steps) before
  the budget is spent, a compass search from its best point with what is left (initial step 1 % of the box).

Which is the default was chosen by measurement on the same budget (docs/local_search.md,
``python -m nasp_drake.measure.local_methods``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .pareto import feasible_mask

METHODS = ("slsqp+compass", "slsqp", "cobyqa", "cmaes", "compass")
#: score of an ascent that does not reach orbit, above any that does (payloads are below 10 t and a reached
#: ascent's violation counts at most VIOLATION_CAP); the apogee shortfall is added to it so that a search from
#: there has a slope toward 120 km
FAIL_OFFSET = 1000.0
VIOLATION_CAP = 900.0


class BudgetSpent(Exception):
    """The local search has flown its budget of ascents."""


@dataclass(frozen=True)
class SmoothTarget:
    """What the local search aims at: the tolerances of the selection and the guard on the apogee margin."""

    node_tolerance_deg: float = 0.25
    inclination_tolerance_deg: float = 0.1
    apogee_guard_km: float = 1.0
    lateral: bool = True

    def __post_init__(self):
        for name, lo in (("node_tolerance_deg", 0.0), ("inclination_tolerance_deg", 0.0)):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > lo):
                raise ValueError(f"{name} must be a positive number of degrees, got {v!r}")
        if not (math.isfinite(self.apogee_guard_km) and 0.0 <= self.apogee_guard_km <= 100.0):
            raise ValueError(f"apogee_guard_km must lie in [0, 100] km, got {self.apogee_guard_km!r}")


CONSTRAINT_NAMES = ("node", "inclination", "apogee", "dynamic_pressure", "heat_flux", "axial_acceleration")


def constraints(table: pd.DataFrame, target: SmoothTarget, limits) -> np.ndarray:
    """(rows, 6) constraint values, >= 0 where met (module docstring); -1 where a value is not defined."""
    q_limit, heat_limit, axial_limit = limits
    col = lambda name: table[name].to_numpy(dtype=float) if name in table else np.full(len(table), np.nan)
    node = 1.0 - np.abs(col("node_error_deg")) / target.node_tolerance_deg
    if not target.lateral:
        node = np.ones(len(table))
    incl = 1.0 - np.abs(col("inclination_error_deg")) / target.inclination_tolerance_deg
    apogee = (col("apogee_margin_m") / 1e3 - target.apogee_guard_km) / 10.0
    q = (1.02 * q_limit - col("max_dynamic_pressure_pa")) / (0.02 * q_limit)
    heat = (1.02 * heat_limit - col("max_heat_flux_wm2")) / (0.02 * heat_limit)
    axial = (1.02 * axial_limit - col("max_axial_acceleration_g0")) / (0.02 * axial_limit)
    c = np.column_stack([node, incl, apogee, q, heat, axial])
    return np.where(np.isfinite(c), c, -1.0)


def objective_t(table: pd.DataFrame) -> np.ndarray:
    """Exact-orbit payload [t] of ascents that reach orbit (nan elsewhere)."""
    ok = feasible_mask(table)
    return np.where(ok, table["exact_orbit_payload_kg"].to_numpy(dtype=float) / 1e3, np.nan)


def merit(table: pd.DataFrame, target: SmoothTarget, limits, weight: float = 1.0) -> np.ndarray:
    """The penalised score the derivative-free methods minimise: minus the exact-orbit payload [t] plus ``weight``
    t per unit of constraint violation for an ascent that reaches orbit; FAIL_OFFSET plus the apogee shortfall
    [per 10 km] for one that does not (a slope toward 120 km instead of a plateau)."""
    ok = feasible_mask(table)
    c = constraints(table, target, limits)
    violation = np.minimum(np.maximum(-c, 0.0).sum(axis=1), VIOLATION_CAP)
    payload = objective_t(table)
    margin = table["apogee_margin_m"].to_numpy(dtype=float) if "apogee_margin_m" in table else np.full(len(table), np.nan)
    shortfall = np.where(np.isfinite(margin), np.maximum(-margin, 0.0) / 1e4, 10.0)
    return np.where(ok, -payload + weight * violation, FAIL_OFFSET + shortfall)


def within(table: pd.DataFrame, target: SmoothTarget, limits) -> np.ndarray:
    """Ascents that reach orbit, not failed, with every constraint met (the apogee guard included)."""
    return feasible_mask(table) & (constraints(table, target, limits) >= 0.0).all(axis=1)


class Flyer:
    """Flies unit-box points of a run's problem in batches, keeps every flown row (``log``) and the order they
    were flown, and stops the search when its budget of ascents is spent.

    ``evaluate(problem, points)``: how decision vectors are flown (default refine.evaluate_points, the fast path on
    all cores; refine.LocalMemo.evaluate keeps them for a resumed search)."""

    def __init__(self, problem, lower, upper, budget: int, evaluate=None, label: str = ""):
        from .refine import evaluate_points

        self.problem = problem
        self.lower, self.upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        self.span = np.where(self.upper > self.lower, self.upper - self.lower, 1.0)
        self.budget = int(budget)
        self.evaluate = evaluate if evaluate is not None else evaluate_points
        self.label = label
        self.seen: dict[bytes, dict] = {}
        self.rows: list[dict] = []
        self.flown = 0
        self.wall_s = 0.0

    def to_x(self, u) -> np.ndarray:
        return self.lower + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * self.span

    def to_u(self, x) -> np.ndarray:
        return np.clip((np.asarray(x, dtype=float) - self.lower) / self.span, 0.0, 1.0)

    def fly(self, units) -> pd.DataFrame:
        """The outcome rows of the unit points (rows), flying those not flown before; BudgetSpent when the budget is
        gone before the batch (a batch that starts within the budget is flown whole)."""
        xs = np.atleast_2d(self.to_x(units))
        keys = [x.tobytes() for x in xs]
        missing = sorted({k: i for i, k in enumerate(keys) if k not in self.seen}.values())
        if missing:
            if self.flown >= self.budget:
                raise BudgetSpent(f"{self.flown} ascents flown")
            from . import refine

            if refine.INTERRUPTED:
                raise refine.RefineInterrupted("interrupted during the local search: its flown points are kept "
                                               "(refine_local.partial.csv); the same command continues it")
            start = time.perf_counter()
            table = self.evaluate(self.problem, xs[missing])
            self.wall_s += time.perf_counter() - start
            for i, row in zip(missing, table.to_dict("records")):
                row = {**row, "local_eval": self.flown, "local_method": self.label}
                self.flown += 1
                self.seen[keys[i]] = row
                self.rows.append(row)
        return pd.DataFrame([self.seen[k] for k in keys])

    def table(self) -> pd.DataFrame:
        return pd.DataFrame(self.rows)


@dataclass
class LocalResult:
    method: str
    x: np.ndarray  # best decision within the constraints (or the least violating, see ``met``)
    payload_kg: float  # its exact-orbit payload (nan if nothing reached orbit)
    met: bool  # whether it meets every constraint
    flown: int
    wall_s: float
    log: pd.DataFrame = field(repr=False, default=None)


def best_of(table: pd.DataFrame, names, target: SmoothTarget, limits):
    """The row with the most exact-orbit payload among those meeting every constraint, else the lowest merit."""
    if table.empty:
        return None, False
    ok = within(table, target, limits)
    if ok.any():
        sub = table[ok]
        return sub.loc[sub["exact_orbit_payload_kg"].idxmax()], True
    m = merit(table, target, limits)
    return table.iloc[int(np.argmin(m))], False


def _run_cmaes(flyer, u0, target, limits, sigma0, seed, popsize):
    import cma

    opts = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": int(seed) + 1, "verbose": -9, "maxfevals": 10**9,
            "tolfun": 0.0, "tolx": 1e-6, "tolflatfitness": 10**9, "CMA_stds": None}
    es = cma.CMAEvolutionStrategy(list(u0), sigma0, opts)
    flyer.fly(u0[None, :])
    while not es.stop():
        pop = np.array(es.ask())
        es.tell(list(pop), list(merit(flyer.fly(pop), target, limits)))


def _run_compass(flyer, u0, target, limits, step0=0.05, min_step=1e-3):
    u = np.array(u0, dtype=float)
    best = float(merit(flyer.fly(u[None, :]), target, limits)[0])
    step, n = step0, len(u)
    while step >= min_step:
        poll = np.repeat(u[None, :], 2 * n, axis=0)
        for k in range(n):
            poll[2 * k, k] += step
            poll[2 * k + 1, k] -= step
        poll = np.clip(poll, 0.0, 1.0)
        s = merit(flyer.fly(poll), target, limits)
        k = int(np.argmin(s))
        if s[k] < best:
            best, u = float(s[k]), poll[k]
        else:
            step *= 0.5


class _Smooth:
    """Objective and constraints with forward-difference derivatives, the n + 1 points of one gradient flown as one
    batch and kept for the function values at the same point (scipy asks for them separately)."""

    def __init__(self, flyer, target, limits, h):
        self.flyer, self.target, self.limits, self.h = flyer, target, limits, h

    def _values(self, table):
        payload = objective_t(table)
        f = np.where(np.isfinite(payload), -payload, merit(table, self.target, self.limits))
        return f, constraints(table, self.target, self.limits)

    def at(self, u):
        f, c = self._values(self.flyer.fly(np.asarray(u)[None, :]))
        return float(f[0]), c[0]

    def derivatives(self, u):
        u = np.asarray(u, dtype=float)
        # a step that stays inside the box: backward where the forward step would leave it
        steps = np.where(u + self.h <= 1.0, self.h, -self.h)
        pts = np.vstack([u[None, :], u[None, :] + np.diag(steps)])
        f, c = self._values(self.flyer.fly(pts))
        return (f[1:] - f[0]) / steps, ((c[1:] - c[0]) / steps[:, None]).T


def _run_slsqp(flyer, u0, target, limits, h=2e-3):
    from scipy.optimize import minimize

    s = _Smooth(flyer, target, limits, h)
    minimize(lambda u: s.at(u)[0], u0, method="SLSQP", jac=lambda u: s.derivatives(u)[0],
             bounds=[(0.0, 1.0)] * len(u0),
             constraints=[{"type": "ineq", "fun": lambda u: s.at(u)[1], "jac": lambda u: s.derivatives(u)[1]}],
             options={"maxiter": 10**6, "ftol": 1e-7})


def _run_cobyqa(flyer, u0, target, limits, radius0=0.05):
    from scipy.optimize import NonlinearConstraint, minimize

    s = _Smooth(flyer, target, limits, 0.0)
    minimize(lambda u: s.at(u)[0], u0, method="COBYQA", bounds=[(0.0, 1.0)] * len(u0),
             constraints=[NonlinearConstraint(lambda u: s.at(u)[1], 0.0, np.inf)],
             options={"maxfev": 10**6, "initial_tr_radius": radius0, "final_tr_radius": 1e-4})


LATERAL_PARAMETERS = ("delta_i0_deg", "steepness", "x_half")


def correct_node(flyer, u0, names, target: SmoothTarget, limits, max_steps: int = 4, h: float = 0.01,
                 max_move: float = 0.25):
    """The predictor of a continuation: move the lateral parameters (delta_i0, b, x_1/2 of eqs 5.26-5.28) onto the
    target node. Each step flies the forward-difference neighbours of the current point in these parameters (one
    batch), then two Gauss-Newton corrections that zero the node error to first order, in one batch: delta_i0
    alone, and the least change of all three (in the unit box; at most ``max_move`` long); it moves to whichever
    has the better merit (:func:`merit`: the exact-orbit payload, which prices node and inclination errors, and the
    constraints), halving both where neither improves. It stops within half the node tolerance or after
    ``max_steps`` steps. Every ascent counts in the budget. Returns the start for the search."""
    idx = [list(names).index(n) for n in LATERAL_PARAMETERS if n in names]
    u = np.array(u0, dtype=float)
    if not idx:
        return u

    def flown(points):
        rows = flyer.fly(np.atleast_2d(points))
        reached = (rows["termination_reason"] == "target_altitude_reached").to_numpy()
        e = rows["node_error_deg"].to_numpy(dtype=float)
        return np.where(reached & np.isfinite(e), e, np.nan), merit(rows, target, limits)

    e0, m0 = flown(u)
    best_u, best_e, best_m = u, float(e0[0]), float(m0[0])
    for _ in range(max_steps):
        if not math.isfinite(best_e) or abs(best_e) <= 0.5 * target.node_tolerance_deg:
            break
        steps = np.array([h if best_u[i] + h <= 1.0 else -h for i in idx])
        probes = np.repeat(best_u[None, :], len(idx), axis=0)
        for j, i in enumerate(idx):
            probes[j, i] += steps[j]
        g = (flown(probes)[0] - best_e) / steps
        if not np.isfinite(g).all():
            break
        moves = []
        if g[0] != 0.0:
            m = np.zeros(len(idx))
            m[0] = -best_e / g[0]
            moves.append(m)
        if g @ g > 0.0:
            moves.append(-best_e * g / (g @ g))
        if not moves:
            break
        moves = [m * min(1.0, max_move / float(np.linalg.norm(m))) for m in moves]
        for _halving in range(3):
            trials = np.repeat(best_u[None, :], len(moves), axis=0)
            for j, m in enumerate(moves):
                trials[j, idx] = np.clip(best_u[idx] + m, 0.0, 1.0)
            e, m_ = flown(trials)
            j = int(np.argmin(m_))
            if m_[j] < best_m and math.isfinite(e[j]):
                break
            moves = [m * 0.5 for m in moves]
        else:
            break
        best_u, best_e, best_m = trials[j], float(e[j]), float(m_[j])
    return best_u


def local_search(problem, x0, lower, upper, method: str = "cmaes", budget: int = 300,
                 target: SmoothTarget | None = None, seed: int = 0, sigma0: float = 0.05, popsize: int = 16,
                 evaluate=None, predict_node: bool = False) -> LocalResult:
    """Maximise the exact-orbit payload from ``x0`` within the run's box (lower, upper) by ``method``, flying at
    most ``budget`` ascents (the last batch may go over by less than one batch). Returns the best point found.

    ``predict_node``: first move delta_i0 alone onto the target node (:func:`correct_node`; a continuation's start,
    another launch time's ascent, misses it by what the Earth turned in between)."""
    if method not in METHODS:
        raise ValueError(f"unknown local method {method!r}; accepted: {', '.join(METHODS)}")
    if not (isinstance(budget, (int, np.integer)) and budget >= 1):
        raise ValueError(f"the local search's budget must be a positive number of ascents, got {budget!r}")
    target = target if target is not None else SmoothTarget(lateral=problem.lateral)
    settings = problem.scenario.settings
    from ..outcome.objectives import AXIAL_LOAD_LIMIT_G0

    limits = (settings.dynamic_pressure_limit, settings.heat_flux_limit, AXIAL_LOAD_LIMIT_G0)
    flyer = Flyer(problem, lower, upper, budget, evaluate=evaluate, label=method)
    u0 = flyer.to_u(x0)
    try:
        if predict_node:
            u0 = correct_node(flyer, u0, problem.names, target, limits)
        if method == "cmaes":
            _run_cmaes(flyer, u0, target, limits, sigma0, seed, popsize)
        elif method == "slsqp":
            _run_slsqp(flyer, u0, target, limits)
        elif method == "slsqp+compass":
            _run_slsqp(flyer, u0, target, limits)
            row, _ = best_of(flyer.table(), problem.names, target, limits)
            u1 = flyer.to_u(row[list(problem.names)].to_numpy(dtype=float)) if row is not None else u0
            _run_compass(flyer, u1, target, limits, step0=0.01)
        elif method == "cobyqa":
            _run_cobyqa(flyer, u0, target, limits, radius0=sigma0)
        else:
            _run_compass(flyer, u0, target, limits, step0=sigma0)
    except BudgetSpent:
        pass
    log = flyer.table()
    row, met = best_of(log, problem.names, target, limits)
    x = row[list(problem.names)].to_numpy(dtype=float) if row is not None else np.asarray(x0, dtype=float)
    payload = float(row["exact_orbit_payload_kg"]) if row is not None and feasible_mask(row.to_frame().T)[0] else math.nan
    return LocalResult(method, x, payload, bool(met), flyer.flown, flyer.wall_s, log)
