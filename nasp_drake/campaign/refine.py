"""Refinement of a run's front after the global search: a Sobol sample of a box and a local compass search
(thesis 8.3.2 and chapter 10). The command is ``python -m nasp_drake.refine`` (its help describes the method).
"""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pandas as pd

from ..runtime.records import atomic_write
from .pareto import TARGET_ALTITUDE_REASON, feasible_mask, pareto_front

from ..gnc.decision import TABLE_8_13

#: thesis Table 8.14: refined lateral box per launch time [s]: delta_i0 [deg], b [-] (printed negative), x_half [-]
TABLE_8_14 = {
    0: ((-4.0, 4.0), (-5.0, -2.0), (0.2, 0.8)), 1800: ((5.0, 25.0), (-5.0, -2.0), (0.6, 0.9)),
    -1800: ((-20.0, -10.0), (-3.0, -2.0), (0.6, 0.8)), 3600: ((10.0, 44.9), (-4.0, -2.0), (0.6, 0.9)),
    -3600: ((-44.9, -10.0), (-4.0, -2.0), (0.6, 0.9)), 7200: ((30.0, 44.9), (-4.0, -2.0), (0.6, 0.8)),
    -7200: ((-44.9, -25.0), (-3.0, -2.0), (0.7, 0.9)),
}
#: score offset of a feasible point above the accuracy cap in a ``reach`` compass search (f1 is <= 1)
REACH_OFFSET = 10.0


class RefineError(Exception):
    """A run the refinement cannot work on (the message says why)."""


def load_problem(run_dir: Path):
    """The run's AscentProblem, from its checkpoint (the exact scenario and bounds it was optimised with)."""
    from .problem import AscentProblem

    path = Path(run_dir) / "checkpoint.pkl"
    if not path.exists():
        raise RefineError(f"{run_dir}: no checkpoint.pkl (not a run directory of python -m nasp_drake.optimize)")
    with open(path, "rb") as fh:
        state = pickle.load(fh)
    return state["population"].problem.extract(AscentProblem)


def thesis_box(problem) -> tuple[np.ndarray, np.ndarray]:
    """Table 8.13 (+ Table 8.14's row for the run's launch time when lateral), in the problem's layout."""
    bounds = dict(TABLE_8_13)
    if problem.lateral:
        t0 = int(round(problem.scenario.launch_time_s))
        if t0 in TABLE_8_14:
            di, b, xh = TABLE_8_14[t0]
            bounds.update(delta_i0_deg=di, steepness=(abs(b[1]), abs(b[0])), x_half=xh)
        else:
            # Table 8.14 refines only 0, +-1800, +-3600, +-7200 s (the thesis skipped +-600 and +-1200 s):
            # elsewhere the lateral parameters keep the run's own bounds
            for k, name in enumerate(problem.names):
                if name in ("delta_i0_deg", "steepness", "x_half"):
                    bounds[name] = (float(problem.lower[k]), float(problem.upper[k]))
    lower = np.array([bounds[n][0] for n in problem.names], dtype=float)
    upper = np.array([bounds[n][1] for n in problem.names], dtype=float)
    return lower, upper


def derived_box(problem, individuals: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The thesis's rule (8.3.4): orbit-reaching individuals' range +- 10 %, alpha nodes down to -1 deg."""
    reached = individuals[individuals["termination_reason"] == TARGET_ALTITUDE_REASON]
    if reached.empty:
        raise RefineError("no individual of this run reached the target altitude: the derived box is undefined "
                          "(use --box thesis)")
    x = reached[list(problem.names)].to_numpy(dtype=float)
    lo, hi = x.min(axis=0), x.max(axis=0)
    pad = 0.1 * (hi - lo)
    lower, upper = lo - pad, hi + pad
    for k, name in enumerate(problem.names):
        if name.startswith("alpha_"):
            lower[k] = min(lower[k], -1.0)
        if name.startswith("gamma_") or name in ("max_equivalence_ratio",):
            lower[k] = max(lower[k], 0.0)
        if name == "steepness":
            lower[k] = max(lower[k], 1e-3)
        if name == "x_half":
            lower[k], upper[k] = max(lower[k], 0.01), min(upper[k], 0.99)
    return lower, upper


def evaluate_points(problem, points: np.ndarray) -> pd.DataFrame:
    """Fly ``points`` (rows in the problem's layout) on the fast path; a generation-file-like table."""
    from ..simulation.evaluate import evaluate_batch

    points = np.atleast_2d(np.asarray(points, dtype=float))
    decisions = [problem._decode(x) for x in points]
    valid = [d for d in decisions if d is not None]
    results = iter(evaluate_batch(valid, problem.scenario, problem.vehicle) if valid else [])
    rows = []
    for x, d in zip(points, decisions):
        r = next(results) if d is not None else None
        row = dict(zip(problem.names, map(float, x)))
        if r is None:
            row.update(f1=1.0, f2=1.0, termination_reason="invalid_decision", payload_kg=0.0, failed=True)
        else:
            row.update(f1=float(r.f1), f2=float(r.f2), termination_reason=r.termination_reason,
                       payload_kg=float(r.payload_kg), failed=bool(r.failed))
        rows.append(row)
    return pd.DataFrame(rows)




def sobol_points(lower, upper, n: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    if n < 1:
        raise RefineError(f"--sobol must be at least 1, got {n}")
    sampler = qmc.Sobol(d=len(lower), scramble=True, seed=seed)
    m = int(math.ceil(math.log2(n)))
    unit = sampler.random_base2(m)[:n]
    # qmc.scale needs lower < upper on every axis; a fixed parameter (lower == upper) stays fixed
    return lower + unit * (upper - lower)


def compass_search(problem, x0, f2_cap, lower, upper, max_polls=8, step0=0.05, min_step=0.003,
                   log: list | None = None, reach: bool = False):
    """Epsilon-constraint compass search from x0: minimise f1 with f2 <= f2_cap and a feasible ascent.

    ``reach=True`` starts from a point that does not meet the cap yet: a feasible point above the cap
    scores ``REACH_OFFSET + f2`` (worse than any point under the cap, f1 <= 1), so the search first
    drives f2 down to the cap and then minimises f1 under it (a lexicographic penalty; infeasible points
    score inf either way). Steps are fractions of the box (upper - lower); every polled point is
    appended to ``log`` (a list of one-row tables). Returns (best x, best score): the score is f1 once
    the cap is met, ``REACH_OFFSET + f2`` while it is not, inf if nothing feasible was found.
    """
    span = np.where(upper > lower, upper - lower, 1.0)
    x = np.clip(np.asarray(x0, dtype=float), lower, upper)
    start = evaluate_points(problem, x[None, :])
    if log is not None:
        log.append(start)

    def score(table):
        feasible = feasible_mask(table)
        f2 = table["f2"].to_numpy()
        ok = feasible & (f2 <= f2_cap)
        above = np.where(feasible, REACH_OFFSET + f2, np.inf) if reach else np.inf
        return np.where(ok, table["f1"].to_numpy(), above)

    best = float(score(start)[0])
    step = step0
    polls = 0
    n = len(x)
    while polls < max_polls and step >= min_step:
        poll = np.repeat(x[None, :], 2 * n, axis=0)
        for k in range(n):
            poll[2 * k, k] += step * span[k]
            poll[2 * k + 1, k] -= step * span[k]
        poll = np.clip(poll, lower, upper)
        table = evaluate_points(problem, poll)
        polls += 1
        if log is not None:
            log.append(table)
        s = score(table)
        k = int(np.argmin(s))
        if s[k] < best:
            best, x = float(s[k]), poll[k]
        else:
            step *= 0.5
    return x, best


def merge_front(run_dir: Path, names) -> pd.DataFrame:
    """Rewrite front.csv from the last generation and all refinement points (distinct, feasible, non-dominated)."""
    run_dir = Path(run_dir)
    gens = sorted((run_dir / "generations").glob("gen_*.csv"))
    parts = [pd.read_csv(gens[-1]).assign(source=gens[-1].stem)] if gens else []
    parts += [pd.read_csv(p).assign(source=p.stem) for p in sorted(run_dir.glob("refine_*.csv"))]
    if not parts:
        raise RefineError(f"{run_dir}: nothing to merge")
    table = pd.concat(parts, ignore_index=True)
    front = pareto_front(table, names)
    front_csv, global_csv = run_dir / "front.csv", run_dir / "front_global.csv"
    if front_csv.exists() and not global_csv.exists():
        front_csv.replace(global_csv)
    atomic_write(front_csv, front.to_csv(index=False))
    return front


def local_starts(front: pd.DataFrame, k: int, accuracy: float | None) -> tuple[pd.DataFrame, np.ndarray, np.ndarray]:
    """The front members the local refinement starts from, each with its f2 cap and whether it must reach it.

    Without ``accuracy``: k members spread along the front (sorted by f1), each capped at its own f2.
    With ``accuracy`` (the report's selection threshold, thesis 8.3.4): k members spread over the front
    members that already meet it, capped at their own f2; if fewer than k meet it, the rest are the
    most accurate members above it, which must first reach ``accuracy`` (``reach``).
    """
    front = front.sort_values("f1").reset_index(drop=True)
    if accuracy is None:
        picks = np.unique(np.linspace(0, len(front) - 1, min(k, len(front))).round().astype(int))
        starts = front.iloc[picks]
        return starts, starts["f2"].to_numpy(dtype=float), np.zeros(len(starts), dtype=bool)
    good = front[front["f2"] <= accuracy].reset_index(drop=True)
    picks = np.unique(np.linspace(0, len(good) - 1, min(k, len(good))).round().astype(int)) if len(good) else []
    chosen = good.iloc[picks]
    rest = front[front["f2"] > accuracy].sort_values("f2").head(k - len(chosen))
    starts = pd.concat([chosen, rest])
    caps = np.concatenate([chosen["f2"].to_numpy(dtype=float), np.full(len(rest), float(accuracy))])
    reach = np.concatenate([np.zeros(len(chosen), dtype=bool), np.ones(len(rest), dtype=bool)])
    return starts, caps, reach


def refine_run(run_dir: Path, sobol: int = 256, local: int = 3, local_iterations: int = 8, box: str = "thesis",
               seed: int = 2022, quiet: bool = False, accuracy: float | None = None) -> dict:
    """Sobol sample and local refinement of one run; returns counts and the best payloads before/after.

    ``accuracy``: see :func:`local_starts` (None: the thesis-agnostic spread along the front)."""
    run_dir = Path(run_dir)
    problem = load_problem(run_dir)
    gens = sorted((run_dir / "generations").glob("gen_*.csv"))
    if not gens:
        raise RefineError(f"{run_dir}: no generation files")
    history = pd.concat([pd.read_csv(g) for g in gens], ignore_index=True)
    last = pd.read_csv(gens[-1])
    if box == "thesis":
        lower, upper = thesis_box(problem)
    elif box == "derived":
        lower, upper = derived_box(problem, history)
    else:
        raise RefineError(f"unknown box {box!r}; accepted: thesis, derived")
    before = last[feasible_mask(last)]
    out = {"run": str(run_dir), "box": box, "best_payload_before_kg":
           float(before["payload_kg"].max()) if not before.empty else float("nan")}
    if sobol > 0:
        if not quiet:
            print(f"{run_dir}: Sobol sample of {sobol} points in the {box} box", flush=True)
        table = evaluate_points(problem, sobol_points(lower, upper, sobol, seed))
        atomic_write(run_dir / "refine_sobol.csv", table.to_csv(index=False))
        out["sobol_feasible"] = int(feasible_mask(table).sum())
    if local > 0:
        front = merge_front(run_dir, problem.names)
        if front.empty:
            out["local_starts"] = 0
        else:
            starts, caps, reach = local_starts(front, local, accuracy)
            log = []
            # the local box: the refined box, widened to hold the starting points
            x_starts = starts[list(problem.names)].to_numpy(dtype=float)
            lo, hi = np.minimum(lower, x_starts.min(axis=0)), np.maximum(upper, x_starts.max(axis=0))
            for i, (_, row) in enumerate(starts.iterrows()):
                if not quiet:
                    print(f"{run_dir}: local refinement {i + 1}/{len(starts)} from f1 {row['f1']:.4f}, "
                          f"f2 {row['f2']:.4f}" + (f" (first down to f2 <= {caps[i]:g})" if reach[i] else ""),
                          flush=True)
                compass_search(problem, row[list(problem.names)].to_numpy(dtype=float), float(caps[i]), lo, hi,
                               max_polls=local_iterations, log=log, reach=bool(reach[i]))
            table = pd.concat(log, ignore_index=True)
            atomic_write(run_dir / "refine_local.csv", table.to_csv(index=False))
            out["local_starts"] = len(starts)
            out["local_evaluations"] = len(table)
    front = merge_front(run_dir, problem.names)
    out["front_size"] = len(front)
    out["best_payload_after_kg"] = float(front["payload_kg"].max()) if not front.empty else float("nan")
    return out
