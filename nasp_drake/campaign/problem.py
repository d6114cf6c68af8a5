"""The ascent as a pygmo user-defined problem (two objectives: f1 propellant, f2 orbit accuracy).

Decision-vector layout (degrees and kilometres, as the thesis tables; see nasp_drake.gnc.decision):

    longitudinal (12): gamma_1..6_deg, alpha_1..3_deg, pull_up_altitude_km, cutoff_altitude_km,
                       max_equivalence_ratio
    lateral (15):      the same, then delta_i0_deg, steepness, x_half

Objectives: f1 (eq 5.17) and f2 (eq 5.18 longitudinal, eq 5.30 lateral), after the
circularisation of eqs 5.22-5.23; a failed run gets f1 = f2 = 1 (eq 5.14) by the scenario's
``failure_rule`` ("strict" by default: not reaching the target altitude, or a Table 8.6 limit
broken by more than 2 %; "thesis": eq 5.14 as printed; see gnc/objectives.py). A vector outside
the model's domain (decision.DOMAIN, pull-up above cut-off) is failed without flying. ``batch_fitness`` runs the fast
path on all cores. The problem pickles cleanly: it holds the scenario, the bounds and the table
directory, and loads the vehicle tables again where it is unpickled.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..gnc.decision import LATERAL_NAMES, LONGITUDINAL_NAMES, TABLE_8_13, Decision, domain_text, in_domain
from ..simulation.scenario import AscentScenario
from ..simulation.evaluate import evaluate, evaluate_batch
from ..model.vehicle.tables import DEFAULT_TABLE_DIR

_GAMMA = [f"gamma_{i}_deg" for i in range(1, 7)]
_ALPHA = [f"alpha_{i}_deg" for i in range(1, 4)]

#: named bound presets (by parameter name, degrees / km)
BOUND_PRESETS = {
    # thesis Table 8.7: reduced search space of the longitudinal ascent
    "table-8.7": {**{g: (0.0, 60.0) for g in _GAMMA}, **{a: (1.0, 4.0) for a in _ALPHA},
                  "pull_up_altitude_km": (40.0, 60.0), "cutoff_altitude_km": (60.0, 80.0),
                  "max_equivalence_ratio": (0.0, 10.0)},
    # thesis Table 8.9: refined search space for the ascent with lateral motion
    "table-8.9": {"gamma_1_deg": (16.0, 24.0), "gamma_2_deg": (22.0, 29.0), "gamma_3_deg": (2.0, 5.5),
                  "gamma_4_deg": (0.0, 0.5), "gamma_5_deg": (0.0, 0.5), "gamma_6_deg": (0.0, 0.5),
                  **{a: (1.0, 4.0) for a in _ALPHA}, "pull_up_altitude_km": (45.0, 55.0),
                  "cutoff_altitude_km": (60.0, 80.0), "max_equivalence_ratio": (0.9, 1.5)},
    # thesis Table 8.13: refined longitudinal search space (local refinement, Sobol analysis)
    "table-8.13": dict(TABLE_8_13),
}
#: thesis Tables 5.9 / 8.12 for the lateral parameters (b in [2, 5]; Table 8.14's negative b is |b|)
LATERAL_BOUNDS = {"delta_i0_deg": (-45.0, 45.0), "steepness": (2.0, 5.0), "x_half": (0.1, 0.9)}


def resolve_bounds(preset: str, lateral: bool, overrides: dict | None = None):
    """(names, lower, upper) of a preset with per-parameter overrides; checks lower <= upper."""
    if preset not in BOUND_PRESETS:
        raise ValueError(f"unknown bounds preset {preset!r}; accepted: {', '.join(BOUND_PRESETS)}")
    bounds = dict(BOUND_PRESETS[preset])
    if lateral:
        bounds.update(LATERAL_BOUNDS)
    names = LATERAL_NAMES if lateral else LONGITUDINAL_NAMES
    if not isinstance(overrides or {}, dict):
        raise ValueError(f"bound_overrides must be a table of name = [lower, upper], got {overrides!r}")
    for key, value in (overrides or {}).items():
        if key not in names:
            raise ValueError(f"unknown decision parameter {key!r} in bounds; accepted: {', '.join(names)}")
        if (not isinstance(value, (list, tuple)) or len(value) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            raise ValueError(f"bounds of {key} must be a pair of numbers [lower, upper], got {value!r}")
        lo, hi = (float(v) for v in value)
        bounds[key] = (lo, hi)
    lower = np.array([bounds[n][0] for n in names], dtype=float)
    upper = np.array([bounds[n][1] for n in names], dtype=float)
    bad = [n for n, lo, hi in zip(names, lower, upper) if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi)]
    if bad:
        raise ValueError(f"bounds with lower > upper (or not finite) for {', '.join(bad)}")
    outside = [f"{n} [{lo:g}, {hi:g}] (meaningful range {domain_text(n)})" for n, lo, hi in zip(names, lower, upper)
               if not (in_domain(n, lo) and in_domain(n, hi))]
    if outside:
        raise ValueError(f"bounds outside the meaningful range: {'; '.join(outside)}")
    return names, lower, upper


# Ctrl-C during an optimisation (optimize.py installs the handler): once set, the remaining
# evaluations of the generation in progress are skipped (given the penalty without flying them) so
# that pygmo returns within about one ascent (one batch chunk on the fast path); the caller then
# discards that generation and keeps the checkpoint of the last finished one. A module-level flag
# because pygmo evaluates copies of the problem, never the instance the caller holds.
INTERRUPTED = False



def batch_chunk() -> int:
    """batch_fitness flies a generation in chunks of this many ascents so that an interrupt is seen
    between chunks (numba's parallel loop cannot be interrupted); the results do not depend on it."""
    import numba
    return max(32, 4 * numba.get_num_threads())


class AscentProblem:
    """pygmo UDP of the ascent; see the module docstring for the decision-vector layout."""

    def __init__(self, scenario: AscentScenario = AscentScenario(), lateral=False, preset="table-8.9",
                 bound_overrides=None, table_dir=DEFAULT_TABLE_DIR):
        self.scenario = scenario
        self.lateral = bool(lateral)
        self.names, self.lower, self.upper = resolve_bounds(preset, self.lateral, bound_overrides)
        self.table_dir = str(table_dir)
        self._vehicle = None
        self.last_results = {}

    # pickling (and pygmo's copies): the scenario, bounds and recorded outcomes travel, the tables do not
    def __getstate__(self):
        state = self.__dict__.copy()
        state["_vehicle"] = None
        return state

    @property
    def vehicle(self):
        if self._vehicle is None:
            # once per process: pygmo copies the problem (and drops the tables) at every evolve
            from ..model.vehicle.data import cached_vehicle
            self._vehicle = cached_vehicle(Path(self.table_dir))
        return self._vehicle

    def decision(self, x) -> Decision:
        """The one decoder: decision vector -> named parameters."""
        return Decision.from_vector(np.asarray(x, dtype=float), lateral=self.lateral)

    def _record(self, x, result):
        self.last_results[np.asarray(x, dtype=float).tobytes()] = result

    def _decode(self, x):
        """Decision, or None for a vector outside the model's domain (e.g. pull-up >= cut-off altitude)."""
        try:
            return self.decision(x)
        except ValueError:
            return None

    def fitness(self, x):
        if INTERRUPTED:
            return [1.0, 1.0]  # never recorded: the generation is discarded
        decision = self._decode(x)
        if decision is None:
            self._record(x, None)
            return [1.0, 1.0]  # the eq 5.14 penalty: an ascent that cannot be flown
        result = evaluate(decision, self.scenario, self.vehicle)
        self._record(x, result)
        return [result.f1, result.f2]

    def batch_fitness(self, dvs):
        dvs = np.asarray(dvs, dtype=float).reshape(-1, len(self.names))
        decisions = [self._decode(x) for x in dvs]
        valid = [d for d in decisions if d is not None]
        flown = []
        chunk = batch_chunk()
        for start in range(0, len(valid), chunk):
            if INTERRUPTED:
                return np.ones(2 * len(dvs))  # never recorded: the generation is discarded
            flown += evaluate_batch(valid[start:start + chunk], self.scenario, self.vehicle)
        results = iter(flown)
        out = []
        for x, d in zip(dvs, decisions):
            r = next(results) if d is not None else None
            self._record(x, r)
            out.append([r.f1, r.f2] if r is not None else [1.0, 1.0])
        return np.array(out).ravel()

    def get_bounds(self):
        return (self.lower.tolist(), self.upper.tolist())

    def get_nobj(self):
        return 2

    def get_name(self):
        return f"nasp_drake ascent ({'lateral' if self.lateral else 'longitudinal'}, t0 = {self.scenario.launch_time_s:g} s)"
