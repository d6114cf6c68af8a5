"""Refinement of a run's front after the global search: a Sobol sample of a box and a local compass search
(thesis 8.3.2 and chapter 10). The command is ``python -m nasp_drake.refine`` (its help describes the method).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pickle
from pathlib import Path

import numpy as np
import pandas as pd

from ..runtime.records import atomic_write, derived_seed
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
    """The run's AscentProblem, from its checkpoint (the exact scenario and bounds it was optimised with), or, where
    the checkpoint is not kept (a committed copy of a run), from its run.json (:func:`problem_from_record`)."""
    from .problem import AscentProblem

    path = Path(run_dir) / "checkpoint.pkl"
    if not path.exists():
        if (Path(run_dir) / "run.json").exists():
            return problem_from_record(Path(run_dir) / "run.json")
        raise RefineError(f"{run_dir}: no checkpoint.pkl nor run.json (not a run directory of python -m "
                          "nasp_drake.optimize)")
    with open(path, "rb") as fh:
        state = pickle.load(fh)
    return state["population"].problem.extract(AscentProblem)


def problem_from_record(run_json: Path):
    """The AscentProblem a run.json describes: its recorded scenario and its configuration's bounds (the same
    problem as the run's checkpoint holds)."""
    from ..model.vehicle.tables import DEFAULT_TABLE_DIR
    from ..simulation.scenario import AscentScenario
    from .problem import AscentProblem

    meta = json.loads(Path(run_json).read_text())
    if "scenario" not in meta:
        raise RefineError(f"{run_json}: no recorded scenario (written by an older version); its checkpoint.pkl is needed")
    config = meta.get("config", {})
    tables = meta.get("tables") or config.get("tables") or str(DEFAULT_TABLE_DIR)
    if not Path(tables).is_dir():
        tables = str(DEFAULT_TABLE_DIR)  # a run made on another machine: this installation's tables
    return AscentProblem(AscentScenario.from_record(meta["scenario"]), lateral=bool(meta.get("lateral")),
                         preset=config.get("bounds", "table-8.9"), bound_overrides=config.get("bound_overrides") or {},
                         table_dir=tables)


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


def local_box(problem) -> tuple[np.ndarray, np.ndarray]:
    """The local search's box: the run's bounds joined with thesis Tables 8.13-8.14 (the refinement's box)."""
    tl, tu = thesis_box(problem)
    return np.minimum(problem.lower, tl), np.maximum(problem.upper, tu)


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
    from ..simulation.scenario import invalid_outcome_row

    points = np.atleast_2d(np.asarray(points, dtype=float))
    decisions = [problem._decode(x) for x in points]
    valid = [d for d in decisions if d is not None]
    results = iter(evaluate_batch(valid, problem.scenario, problem.vehicle) if valid else [])
    rows = []
    for x, d in zip(points, decisions):
        r = next(results) if d is not None else None
        row = dict(zip(problem.names, map(float, x)))
        row.update(r.outcome_row() if r is not None else invalid_outcome_row())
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


def f2_violation(cap: float):
    """The constraint f2 <= cap as a violation (0 where met, f2 - cap above it)."""
    def violation(table: pd.DataFrame) -> np.ndarray:
        return np.maximum(table["f2"].to_numpy(dtype=float) - cap, 0.0)
    return violation


def tolerance_violation(node_tolerance_deg: float, inclination_tolerance_deg: float, lateral: bool = True):
    """The constraints |node error| <= tol and |inclination error| <= tol (degrees) as one violation: the sum of
    the excesses, each over its tolerance (0 where both are met; the node only for a lateral problem)."""
    def violation(table: pd.DataFrame) -> np.ndarray:
        incl = np.abs(table["inclination_error_deg"].to_numpy(dtype=float))
        out = np.maximum(incl - inclination_tolerance_deg, 0.0) / inclination_tolerance_deg
        if lateral:
            node = np.abs(table["node_error_deg"].to_numpy(dtype=float))
            out = out + np.maximum(node - node_tolerance_deg, 0.0) / node_tolerance_deg
        return np.where(np.isfinite(out), out, np.inf)
    return violation


class LocalMemo:
    """The points the local refinement has flown, kept in ``refine_local.partial.csv`` as they finish, so that an
    interrupted refinement flies only what it had not: the compass search is deterministic, so the same command
    retraces the finished polls from the memo (same bits: the file is read back with round-trip precision) and
    goes on from the first unfinished one. The memo belongs to one run key (settings, code and tables); another
    key starts it again."""

    def __init__(self, problem, path: Path, key: str):
        self.problem, self.path, self.key = problem, Path(path), str(key)
        self.rows: dict[bytes, dict] = {}
        self.table = pd.DataFrame()
        if self.path.exists():
            # pandas 3 reads floats back exactly by default; pandas 2 needs the round-trip parser
            exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
            table = pd.read_csv(self.path, **exact)
            if not table.empty and "memo_key" in table and str(table["memo_key"].iloc[0]) == self.key:
                self.table = table
                names = list(problem.names)
                for row in table.drop(columns="memo_key").to_dict("records"):
                    self.rows[np.array([row[n] for n in names], dtype=float).tobytes()] = row
        self.reused = 0

    def evaluate(self, problem, points: np.ndarray) -> pd.DataFrame:
        """:func:`evaluate_points`, flying only the points the memo does not hold."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        keys = [x.tobytes() for x in points]
        missing = [i for i, k in enumerate(keys) if k not in self.rows]
        if missing:
            flown = evaluate_points(problem, points[missing])
            for i, row in zip(missing, flown.to_dict("records")):
                self.rows[keys[i]] = row
            self.table = pd.concat([self.table, flown.assign(memo_key=self.key)], ignore_index=True)
            atomic_write(self.path, self.table.to_csv(index=False))
        self.reused += len(points) - len(missing)
        return pd.DataFrame([self.rows[k] for k in keys])


def compass_search(problem, x0, f2_cap, lower, upper, max_polls=8, step0=0.05, min_step=0.003,
                   log: list | None = None, reach: bool = False, violation=None, evaluate=None):
    """Epsilon-constraint compass search from x0: minimise f1 (most payload) subject to a feasible ascent and a
    constraint: f2 <= f2_cap (default), or ``violation(table) <= 0`` (e.g. :func:`tolerance_violation`).

    ``reach=True`` starts from a point that does not meet the constraint yet: a feasible point that violates it
    scores ``REACH_OFFSET + violation`` (worse than any point that meets it, f1 <= 1), so the search first
    drives the violation to zero and then minimises f1 under it (a lexicographic penalty; infeasible points
    score inf either way). Steps are fractions of the box (upper - lower); every polled point is
    appended to ``log`` (a list of one-row tables). Returns (best x, best score): the score is f1 once
    the constraint is met, ``REACH_OFFSET + violation`` while it is not, inf if nothing feasible was found.
    ``evaluate(problem, points)``: how points are flown (default :func:`evaluate_points`; :class:`LocalMemo`'s
    keeps them for a resumed refinement).
    """
    evaluate_points_ = evaluate if evaluate is not None else evaluate_points
    violation = violation if violation is not None else f2_violation(f2_cap)
    span = np.where(upper > lower, upper - lower, 1.0)
    x = np.clip(np.asarray(x0, dtype=float), lower, upper)
    start = evaluate_points_(problem, x[None, :])
    if log is not None:
        log.append(start)

    def score(table):
        feasible = feasible_mask(table)
        v = violation(table)
        ok = feasible & (v <= 0.0)
        above = np.where(feasible, REACH_OFFSET + v, np.inf) if reach else np.inf
        return np.where(ok, table["f1"].to_numpy(), above)

    best = float(score(start)[0])
    step = step0
    polls = 0
    n = len(x)
    while polls < max_polls and step >= min_step:
        if INTERRUPTED:
            raise RefineInterrupted("interrupted during the local refinement: its finished polls are kept "
                                    "(refine_local.partial.csv, and the Sobol sample); the same command continues it")
        poll = np.repeat(x[None, :], 2 * n, axis=0)
        for k in range(n):
            poll[2 * k, k] += step * span[k]
            poll[2 * k + 1, k] -= step * span[k]
        poll = np.clip(poll, lower, upper)
        table = evaluate_points_(problem, poll)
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


def tolerance_starts(front: pd.DataFrame, k: int, violation) -> tuple[pd.DataFrame, np.ndarray]:
    """The feasible members the local refinement starts from in tolerance mode: the k with the most payload among
    those within the tolerances, then the least violating others (which must first reach them); and the mask of
    those that must reach."""
    v = violation(front)
    ok = front[v <= 0.0].sort_values("payload_kg", ascending=False).head(k)
    rest = front.assign(_v=v)[v > 0.0].sort_values("_v").head(k - len(ok)).drop(columns="_v")
    starts = pd.concat([ok, rest])
    return starts, np.concatenate([np.zeros(len(ok), dtype=bool), np.ones(len(rest), dtype=bool)])


#: Ctrl-C during a refinement (nasp_drake.refine installs the handler): the Sobol sample stops after the chunk in
#: flight (numba's parallel loop cannot be interrupted), keeps the finished points and is continued by the same
#: command
INTERRUPTED = False


class RefineInterrupted(Exception):
    """Ctrl-C stopped the refinement; the message says what was kept."""


def _sobol_sample(run_dir: Path, problem, points: np.ndarray, box: str, seed: int, quiet: bool) -> pd.DataFrame:
    """The Sobol points flown in chunks with a progress bar; the finished ones are kept in
    ``refine_sobol.partial.csv`` (with the sample's seed), so that an interrupted sample continues where it stopped."""
    from tqdm import tqdm

    from .problem import batch_chunk

    partial = run_dir / "refine_sobol.partial.csv"
    done = pd.read_csv(partial) if partial.exists() else pd.DataFrame()
    if not done.empty and ("sobol_seed" not in done or done["sobol_seed"].iloc[0] != seed):
        done = pd.DataFrame()  # another sample (seed or size): start it again
    done = done.iloc[:len(points)]
    parts = [done] if not done.empty else []
    chunk = batch_chunk()
    with tqdm(total=len(points), initial=len(done), disable=quiet, unit="ascent",
              desc=f"{run_dir}: Sobol sample ({box} box)") as bar:
        for start in range(len(done), len(points), chunk):
            if INTERRUPTED:
                raise RefineInterrupted(f"interrupted: {sum(len(p) for p in parts)} of {len(points)} Sobol points of "
                                        f"{run_dir} are kept; the same command continues the sample")
            table = evaluate_points(problem, points[start:start + chunk]).assign(sobol_seed=seed)
            parts.append(table)
            atomic_write(partial, pd.concat(parts, ignore_index=True).to_csv(index=False))
            bar.update(len(table))
    return pd.concat(parts, ignore_index=True).drop(columns="sobol_seed")


def refine_run(run_dir: Path, sobol: int = 256, local: int = 3, local_iterations: int = 8, box: str = "thesis",
               seed: int = 2022, quiet: bool = False, accuracy: float | None = None,
               tolerances: tuple[float, float] | None = None) -> dict:
    """Sobol sample and local refinement of one run; returns counts and the best payloads before/after.

    ``seed``: the refinement's own seed; the Sobol scrambling draws from it together with the run's optimiser
    seed and launch time (runtime.records.derived_seed), so that no two runs share a sample.
    ``accuracy``: see :func:`local_starts` (None: the thesis-agnostic spread along the front).
    ``tolerances``: (node, inclination) [deg]: the local refinement maximises payload within them instead (the
    report's selection), from the feasible individuals of the last generation and the Sobol sample."""
    run_dir = Path(run_dir)
    problem = load_problem(run_dir)
    meta = json.loads((run_dir / "run.json").read_text()) if (run_dir / "run.json").exists() else {}
    sobol_seed = derived_seed("refine-sobol", int(seed), meta.get("seed"), meta.get("launch_time_s"))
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
    out = {"run": str(run_dir), "box": box, "sobol_seed": sobol_seed, "best_payload_before_kg":
           float(before["payload_kg"].max()) if not before.empty else float("nan")}
    if sobol > 0:
        table = _sobol_sample(run_dir, problem, sobol_points(lower, upper, sobol, sobol_seed), box, sobol_seed, quiet)
        atomic_write(run_dir / "refine_sobol.csv", table.to_csv(index=False))
        (run_dir / "refine_sobol.partial.csv").unlink(missing_ok=True)
        out["sobol_feasible"] = int(feasible_mask(table).sum())
    if local > 0:
        front = merge_front(run_dir, problem.names)
        violation = None
        if tolerances is not None:
            # the selection's constraint: every feasible point is a candidate, not only the front's
            violation = tolerance_violation(tolerances[0], tolerances[1], problem.lateral)
            pool = pd.concat([last] + ([pd.read_csv(run_dir / "refine_sobol.csv")]
                                       if (run_dir / "refine_sobol.csv").exists() else []), ignore_index=True)
            front = pool[feasible_mask(pool)].drop_duplicates(subset=list(problem.names))
            if not front.empty and "node_error_deg" not in front.columns:
                raise RefineError(f"{run_dir}: its generation files predate the node and inclination error columns; "
                                  "run the optimisation again to refine by tolerances")
        if front.empty:
            out["local_starts"] = 0
        else:
            if violation is not None:
                starts, reach = tolerance_starts(front, local, violation)
                caps = np.ones(len(starts))
            else:
                starts, caps, reach = local_starts(front, local, accuracy)
            log = []
            memo = LocalMemo(problem, run_dir / "refine_local.partial.csv", meta.get("run_key", ""))
            # the local box: the refined box, widened to hold the starting points
            x_starts = starts[list(problem.names)].to_numpy(dtype=float)
            lo, hi = np.minimum(lower, x_starts.min(axis=0)), np.maximum(upper, x_starts.max(axis=0))
            for i, (_, row) in enumerate(starts.iterrows()):
                if not quiet:
                    aim = "first into the tolerances" if violation is not None else f"first down to f2 <= {caps[i]:g}"
                    print(f"{run_dir}: local refinement {i + 1}/{len(starts)} from f1 {row['f1']:.4f}, "
                          f"f2 {row['f2']:.4f}" + (f" ({aim})" if reach[i] else ""), flush=True)
                compass_search(problem, row[list(problem.names)].to_numpy(dtype=float), float(caps[i]), lo, hi,
                               max_polls=local_iterations, log=log, reach=bool(reach[i]), violation=violation,
                               evaluate=memo.evaluate)
            table = pd.concat(log, ignore_index=True)
            atomic_write(run_dir / "refine_local.csv", table.to_csv(index=False))
            (run_dir / "refine_local.partial.csv").unlink(missing_ok=True)
            out["local_reused"] = memo.reused
            out["local_starts"] = len(starts)
            out["local_evaluations"] = len(table)
    front = merge_front(run_dir, problem.names)
    # the run stays whole: its selected individuals, their trajectories and its plots include the refined points
    from .optimizer import config_of, finish_run
    if meta:
        finish_run(dataclasses.replace(config_of(meta), quiet=True), run_dir, last, problem)
    out["front_size"] = len(front)
    out["best_payload_after_kg"] = float(front["payload_kg"].max()) if not front.empty else float("nan")
    return out
