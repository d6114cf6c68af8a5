"""The optimiser of the ascent (pygmo MOEA/D, thesis chapters 5 and 8): a campaign's configuration, its runs
and what each run writes. The command is ``python -m nasp_drake.optimize`` (its help describes the outputs).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pickle
import shutil
import signal
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from ..runtime.records import (atomic_write, atomic_write_bytes, case_hash, code_fingerprint, fingerprints,
                              tables_fingerprint, versions)
from .pareto import distinct, feasible, pareto_front, select_individuals

from ..model.mission import DEFAULT_MASS_PRESET
from ..model.vehicle.tables import DEFAULT_TABLE_DIR

THESIS_LAUNCH_TIMES = (0, 600, -600, 1200, -1200, 1800, -1800, 3600, -3600, 7200, -7200)
#: seconds per ascent on one core (a whole ascent to orbit on this project's 2-core machine, 0.2-0.4 s measured by
#: nasp_drake.benchmarks after issue 11; failures end sooner), for the plan line
SECONDS_PER_ASCENT = 0.3
#: |t0| beyond a day is no launch window (the Earth's orientation repeats after a sidereal day)
MAX_LAUNCH_TIME_S = 86400.0
#: largest accepted sizes (the thesis: 300 x 500; far beyond them a run would not fit in memory or a lifetime)
MAX_POPULATION, MAX_GENERATIONS = 100_000, 1_000_000
#: exit status of a run stopped by Ctrl-C (the shell's 128 + SIGINT)
EXIT_INTERRUPTED = 130


class OptimizeError(ValueError):
    """A refusal of the optimise command: one line for the user, exit status 2."""


















@dataclasses.dataclass
class RunConfig:
    """Settings of one optimisation campaign (all from flags or TOML)."""

    out: str
    population: int = 300
    generations: int = 500
    seeds: tuple = (100,)
    algorithm: str = "moead_gen"  # each generation in one batch on all cores (issue 11); "moead": the thesis's
    lateral: bool = False
    launch_times: tuple = (0.0,)
    bounds: str = "table-8.9"
    bound_overrides: dict = dataclasses.field(default_factory=dict)
    target_raan_deg: float | None = None
    tables: str = str(DEFAULT_TABLE_DIR)
    control_law: str = "robust"  # GncSettings.control_law: "robust" (issue 12) or "thesis" (chapter 6 as printed)
    # masses: a mission.MASS_PRESETS name; chapter 8's by default, as the optimiser reproduces chapter 8's results
    mass_preset: str = DEFAULT_MASS_PRESET
    duration_s: float = 4000.0  # [s] time limit of an ascent (thesis Table 5.11); shorter for quick looks and tests
    take_off_mass_kg: float | None = None  # [kg] overrides the preset's take-off mass
    empty_mass_kg: float | None = None  # [kg] overrides the preset's empty mass
    quiet: bool = False
    failure_rule: str = "strict"  # outcome.objectives.FAILURE_RULES: "strict" (default) or "thesis" (eq 5.14)
    #: outcome.objectives.INSERTIONS: "true" (default: onto the circular target-altitude orbit) or "thesis" (eq 5.23)
    insertion: str = "true"
    mock_decision_vector: str | None = None  # JSON decision vector of the lateral mock run (default: Table 8.13 centre)


def _check_types(values: dict, source: str):
    """Each setting from a TOML file has its type: a wrong one is named with what is accepted."""
    def fail(key, accepted):
        raise OptimizeError(f"{source}: {key} = {values[key]!r} is not {accepted}")

    def is_int(v):
        return isinstance(v, int) and not isinstance(v, bool)

    def is_num(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    for key in ("population", "generations"):
        if key in values and not is_int(values[key]):
            fail(key, "a whole number")
    for key in ("algorithm", "bounds", "tables", "out", "failure_rule", "mock_decision_vector", "control_law",
                "mass_preset", "insertion"):
        if key in values and not isinstance(values[key], str):
            fail(key, "a string")
    for key in ("lateral", "quiet"):
        if key in values and not isinstance(values[key], bool):
            fail(key, "true or false (a TOML boolean, unquoted)")
    if "seeds" in values and not (isinstance(values["seeds"], (list, tuple)) and len(values["seeds"]) > 0
                                  and all(is_int(v) for v in values["seeds"])):
        fail("seeds", "a non-empty list of whole numbers, e.g. seeds = [100, 200]")
    if "launch_times" in values and not (isinstance(values["launch_times"], (list, tuple))
                                         and len(values["launch_times"]) > 0
                                         and all(is_num(v) for v in values["launch_times"])):
        fail("launch_times", "a non-empty list of numbers [s], e.g. launch_times = [0, 3600]")
    if values.get("target_raan_deg") is not None and not is_num(values["target_raan_deg"]):
        fail("target_raan_deg", "a number [deg]")
    for key in ("take_off_mass_kg", "empty_mass_kg"):
        if values.get(key) is not None and not is_num(values[key]):
            fail(key, "a number [kg]")
    if "duration_s" in values and not is_num(values["duration_s"]):
        fail("duration_s", "a number [s]")
    if "bound_overrides" in values and not isinstance(values["bound_overrides"], dict):
        fail("bound_overrides", "a table of name = [lower, upper]")


def validate_config(config: RunConfig):
    """Every setting in its accepted range (raises OptimizeError naming the setting and the range)."""
    from ..outcome.objectives import FAILURE_RULES, INSERTIONS
    from .problem import resolve_bounds
    if config.population < 5:
        raise OptimizeError(f"--population must be at least 5 (MOEA/D neighbourhoods), got {config.population}")
    if config.population > MAX_POPULATION or config.generations > MAX_GENERATIONS:
        raise OptimizeError(f"--population must be in [5, {MAX_POPULATION:,}] and --generations in [1, "
                            f"{MAX_GENERATIONS:,}] (the thesis: 300 x 500), got {config.population} x "
                            f"{config.generations}")
    if config.generations < 1:
        raise OptimizeError(f"--generations must be at least 1, got {config.generations}")
    if config.algorithm not in ("moead", "moead_gen"):
        raise OptimizeError(f"algorithm must be moead or moead_gen, got {config.algorithm!r}")
    if config.failure_rule not in FAILURE_RULES:
        raise OptimizeError(f"failure rule must be one of {', '.join(FAILURE_RULES)}, got {config.failure_rule!r}")
    if config.insertion not in INSERTIONS:
        raise OptimizeError(f"insertion must be one of {', '.join(INSERTIONS)}, got {config.insertion!r}")
    if not (math.isfinite(config.duration_s) and 0.0 < config.duration_s <= 4000.0):
        raise OptimizeError(f"--duration must be in (0, 4000] s (thesis Table 5.11), got {config.duration_s}")
    if config.control_law not in ("robust", "thesis"):
        raise OptimizeError(f"control law must be robust or thesis, got {config.control_law!r}")
    for key in ("take_off_mass_kg", "empty_mass_kg"):
        value = getattr(config, key)
        if value is not None and not (math.isfinite(value) and value > 0.0):
            raise OptimizeError(f"--{key.replace('_', '-')} must be a positive number of kg, got {value!r}")
    try:
        take_off, empty = run_masses(config)
    except ValueError as exc:
        raise OptimizeError(f"--mass-preset: {exc}") from None
    if not empty < take_off:
        raise OptimizeError(f"the take-off mass ({take_off:g} kg) must exceed the empty mass ({empty:g} kg)")
    bad_seeds = [s for s in config.seeds if not 0 <= s < 2 ** 32]
    if bad_seeds:
        raise OptimizeError(f"seeds must lie in [0, 2^32) (pygmo's unsigned seeds), got {bad_seeds}")
    if len(set(config.seeds)) != len(config.seeds):
        raise OptimizeError(f"seeds must be distinct (each gets its own run), got {list(config.seeds)}")
    bad_t0 = [t for t in config.launch_times if not (math.isfinite(t) and abs(t) <= MAX_LAUNCH_TIME_S)]
    if bad_t0:
        raise OptimizeError(f"launch times must be finite and within +-{MAX_LAUNCH_TIME_S:g} s "
                            f"(thesis Table 8.10: +-7200 s), got {bad_t0}")
    if len({f"{t:g}" for t in config.launch_times}) != len(config.launch_times):
        raise OptimizeError(f"launch times must be distinct (each gets its own folder), got {list(config.launch_times)}")
    if config.target_raan_deg is not None and not (math.isfinite(config.target_raan_deg)
                                                   and 0.0 <= config.target_raan_deg < 360.0):
        raise OptimizeError(f"--target-raan-deg must be a finite angle in [0, 360) deg, got {config.target_raan_deg}")
    if config.mock_decision_vector is not None:
        from ..gnc.decision import Decision
        try:
            Decision.from_json(config.mock_decision_vector)
        except ValueError as exc:
            raise OptimizeError(f"--mock-decision-vector: {exc}") from None
    if not Path(config.tables).is_dir():
        raise OptimizeError(f"--tables {config.tables}: no such folder (it holds the vehicle tables)")
    try:
        resolve_bounds(config.bounds, config.lateral, config.bound_overrides)
    except ValueError as exc:
        raise OptimizeError(str(exc)) from None


def run_dirs(config: RunConfig):
    """(launch time, seed, directory) of every run of the campaign."""
    root = Path(config.out)
    return [(t0, seed, root / f"t0_{t0:g}s" / f"seed_{seed}") for t0 in config.launch_times for seed in config.seeds]


def plan_text(config: RunConfig) -> str:
    """One line: what the campaign runs and about how long it takes."""
    runs = len(config.launch_times) * len(config.seeds)
    ascents = runs * config.population * (config.generations + 1)
    hours = ascents * SECONDS_PER_ASCENT / 3600.0
    return (f"optimize: {len(config.launch_times)} launch time(s) x {len(config.seeds)} seed(s), population "
            f"{config.population} x {config.generations} generation(s) = {ascents:,} ascents ({config.algorithm}, "
            f"{'lateral' if config.lateral else 'longitudinal'}, {config.failure_rule} failure rule, {config.insertion} "
            f"insertion), about "
            f"{hours:.2g} CPU-hours at {SECONDS_PER_ASCENT} s per ascent, into {config.out}")


def run_key(config: RunConfig, launch_time: float, seed: int) -> str:
    """Hash of everything a run's results depend on but the generation count (a resume may extend it):
    settings, launch time, seed, package version and the fingerprints of the code and tables."""
    settings = {k: v for k, v in dataclasses.asdict(config).items() if k not in ("out", "generations", "quiet")}
    return case_hash(settings, float(launch_time), int(seed), versions().get("nasp_drake"), code_fingerprint(),
                     tables_fingerprint(config.tables))




def run_seed(seed: int, launch_time: float, draw: str) -> int:
    """The seed of one random draw (``draw``: "population", "algorithm") of the run (seed, launch time)."""
    from ..runtime.records import derived_seed
    return derived_seed("optimize", draw, int(seed), float(launch_time))


def _make_algorithm(config: RunConfig, seed: int):
    import pygmo as pg
    neighbours = max(2, min(20, config.population - 1))
    if config.algorithm == "moead":
        return pg.algorithm(pg.moead(gen=1, neighbours=neighbours, seed=seed))
    uda = pg.moead_gen(gen=1, neighbours=neighbours, seed=seed)
    uda.set_bfe(pg.bfe(pg.member_bfe()))
    return pg.algorithm(uda)


def target_raan_from_mock_run(scenario, table_dir, decision_file=None) -> float:
    """Thesis section 8.3.1: the RAAN reached at t0 = 0 with the heading guidance on and no deviation,
    used as the target RAAN of the lateral campaigns [rad]. The decision vector is the centre of
    Table 8.13, or the one in ``decision_file`` (--mock-decision-vector).

    The mock run must reach the target orbit: a run that fails (e.g. on the alpha limit) has no
    meaningful RAAN, and the campaign is refused with the ways out.
    """
    from ..gnc.decision import Decision, nominal_decision
    from ..simulation.evaluate import evaluate
    from ..model.vehicle.data import load_vehicle
    if decision_file is None:
        decision, which = nominal_decision(lateral=True, delta_i0_deg=0.0), "centre of Table 8.13"
    else:
        decision = dataclasses.replace(Decision.from_json(decision_file), lateral=True, delta_i0_deg=0.0)
        which = str(decision_file)
    result = evaluate(decision, dataclasses.replace(scenario, launch_time_s=0.0), load_vehicle(Path(table_dir)))
    if result.failed or result.termination_reason != "target_altitude_reached":
        altitude_km = result.final_altitude_m / 1e3
        raise OptimizeError(
            f"the mock run that sets the target RAAN (t0 = 0, {which}, heading guidance) does not reach "
            f"orbit: it ends on {result.termination_reason} at {result.time_s:.1f} s, {altitude_km:.1f} km"
            f"{' (' + result.failure_reason + ')' if result.failure_reason else ''}; give the target RAAN with "
            f"--target-raan-deg DEG (thesis Table 8.11: 306) or a vector that reaches orbit with "
            f"--mock-decision-vector FILE (e.g. examples/decision_t0_0_reaches_orbit.json)")
    return float(result.kepler_after_circularisation["raan"])


def _current_results(problem, pop) -> dict:
    keys = {np.asarray(x, dtype=float).tobytes() for x in pop.get_x()}
    return {k: v for k, v in problem.last_results.items() if k in keys}


def _population_table(problem, pop) -> pd.DataFrame:
    """One row per individual: decision by name, pygmo's (f1, f2), and the outcome columns of
    simulation.scenario.AscentResult.outcome_row (every row says whether it failed and why)."""
    from ..simulation.scenario import invalid_outcome_row

    rows = []
    for xi, fi in zip(pop.get_x(), pop.get_f()):
        r = problem.last_results.get(np.asarray(xi, dtype=float).tobytes())
        row = dict(zip(problem.names, map(float, xi)))
        row.update(r.outcome_row() if r is not None else invalid_outcome_row())
        row.update(f1=float(fi[0]), f2=float(fi[1]))
        rows.append(row)
    return pd.DataFrame(rows)


class Interrupted(Exception):
    """Ctrl-C stopped the run; the message says what was kept and how to go on."""


def _on_sigint(signum, frame, say=True):
    """First Ctrl-C: let the generation in progress finish within about one ascent (problem.INTERRUPTED
    makes the rest of it skip), then stop; a second Ctrl-C aborts at once (default handler)."""
    from . import problem as problem_module
    problem_module.INTERRUPTED = True
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if say:
        print("\ninterrupt: stopping after the current ascent (Ctrl-C again to abort at once)", file=sys.stderr,
              flush=True)


def _on_sigint_quietly(signum, frame):
    """:func:`_on_sigint` in a helper process of the command (the command itself says it once)."""
    _on_sigint(signum, frame, say=False)


def install_interrupt_handler(at_once=False, quietly=False):
    """Ctrl-C handling of a campaign: the first Ctrl-C stops after the current ascent (:func:`_on_sigint`), or
    with ``at_once`` raises KeyboardInterrupt at once; returns the previous handler (None where this is not
    the main thread, which cannot take signals)."""
    from . import problem as problem_module
    problem_module.INTERRUPTED = False
    try:
        handler = signal.default_int_handler if at_once else _on_sigint_quietly if quietly else _on_sigint
        return signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread
        return None


def _say(config: RunConfig, text: str):
    if not config.quiet:
        print(text, file=sys.stderr, flush=True)


def run_one(config: RunConfig, launch_time: float, seed: int, run_dir: Path, resume=False,
            evaluator=None, initial_x=None, initial_source: str = "") -> pd.DataFrame:
    """One MOEA/D run, or its continuation (``resume``: from its checkpoint, up to ``config.generations``,
    which may be more than the run had: the algorithm state continues, so an extended run equals an
    uninterrupted one); returns the final population table.

    ``evaluator``: a pygmo user-defined bfe for the batches (nasp_drake.campaign.dask_bfe.DaskBatchEvaluator);
    None evaluates them in this process.

    ``initial_x``: decision vectors (rows, the problem's layout) that replace the first individuals of a new run's
    random initial population (continuation across launch times: the accurate ascents of the neighbouring launch
    times, nasp_drake.campaign.window); ``initial_source`` says where they come from (kept in run.json)."""
    import pygmo as pg
    from tqdm import tqdm

    from . import problem as problem_module
    from . import dask_bfe  # where the batches run
    from ..outcome.objectives import TargetOrbit
    from .problem import AscentProblem
    from ..simulation.scenario import AscentScenario

    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "generations").mkdir(exist_ok=True)
    run_json = run_dir / "run.json"
    checkpoint = run_dir / "checkpoint.pkl"
    if resume and checkpoint.exists():
        meta = json.loads(run_json.read_text())
        key = run_key(config, launch_time, seed)
        if meta.get("run_key") != key:
            raise OptimizeError(f"{run_dir} was made by other settings, code or tables (run key {meta.get('run_key')}, "
                                f"now {key}); its algorithm state cannot continue: start a new --out")
        with open(checkpoint, "rb") as fh:
            state = pickle.load(fh)
        algo, pop, generation = state["algorithm"], state["population"], state["generation"]
        problem = pop.problem.extract(AscentProblem)
        if generation > config.generations:
            raise OptimizeError(f"{run_dir} already has {generation} generations; --generations must be at least that")
        meta["config"]["generations"] = config.generations
        meta["finished_unix"] = None
        atomic_write(run_json, json.dumps(meta, indent=2) + "\n")
    else:
        from ..gnc.settings import GncSettings
        take_off, empty = run_masses(config)
        base = AscentScenario(launch_time_s=float(launch_time), failure_rule=config.failure_rule,
                              settings=GncSettings(control_law=config.control_law), insertion=config.insertion,
                              take_off_mass_kg=take_off, empty_mass_kg=empty, duration_s=float(config.duration_s))
        if config.lateral:
            if config.target_raan_deg is not None:
                target_raan, source = math.radians(config.target_raan_deg), "given (--target-raan-deg)"
            else:
                _say(config, "lateral: flying the t0 = 0 mock run for the target RAAN (thesis 8.3.1)")
                target_raan = target_raan_from_mock_run(base, config.tables, config.mock_decision_vector)
                source = ("mock run at t0 = 0 with heading guidance (thesis 8.3.1), "
                          + (config.mock_decision_vector or "centre of Table 8.13"))
        else:
            target_raan, source = TargetOrbit().raan, "unused (longitudinal)"
        scenario = dataclasses.replace(base, target=TargetOrbit()._replace(raan=target_raan))
        problem_udp = AscentProblem(scenario, lateral=config.lateral, preset=config.bounds,
                                    bound_overrides=config.bound_overrides, table_dir=config.tables)
        prob = pg.problem(problem_udp)
        _say(config, f"t0={launch_time:g}s seed={seed}: evaluating the initial population of {config.population} "
                     "(the first ascent compiles the fast-path kernels on first use, 1-2 min)")
        # every random draw of a run derives from its seed and its launch time: the ascent itself does not depend
        # on the launch time (the Earth turns under an axisymmetric J2 field and atmosphere; only the node moves),
        # so runs at other launch times with one seed would otherwise start from the same population
        pop = pg.population(prob, size=config.population, b=dask_bfe.population_bfe(prob, evaluator),
                            seed=run_seed(seed, launch_time, "population"))
        if problem_module.INTERRUPTED:
            shutil.rmtree(run_dir)  # nothing of this run is finished: leave no half-made folder behind
            raise Interrupted(f"interrupted during the initial population of {run_dir} (removed, nothing finished "
                              f"there); continue with: python -m nasp_drake.optimize --resume {config.out}"
                              if resume or any(d.exists() for _, _, d in run_dirs(config)) else
                              f"interrupted during the initial population of {run_dir} (removed, nothing finished "
                              "there); run the command again")
        seeded = []
        if initial_x is not None and len(initial_x):
            lo, hi = (np.asarray(b, dtype=float) for b in prob.get_bounds())
            for i, x in enumerate(np.atleast_2d(np.asarray(initial_x, dtype=float))[:config.population]):
                x = np.clip(x, lo, hi)  # pygmo refuses a vector outside the bounds
                pop.set_x(i, x)
                seeded.append([float(v) for v in x])
        algo = _make_algorithm(config, run_seed(seed, launch_time, "algorithm"))
        generation = 0
        problem = pop.problem.extract(AscentProblem)
        meta = {"config": dataclasses.asdict(config), "launch_time_s": launch_time, "seed": seed,
                "target_orbit": {**{k: float(v) for k, v in scenario.target._asdict().items()}, "raan_rad": target_raan,
                                 "raan_deg": math.degrees(target_raan), "raan_source": source},
                "failure_rule": config.failure_rule, "control_law": config.control_law, "insertion": config.insertion,
                # every setting of the scenario the run flies: report, refine, sweep and simulate --from-run read it
                "scenario": scenario.to_record(), "lateral": bool(config.lateral), "tables": str(config.tables),
                "masses": {"preset": config.mass_preset, "take_off_mass_kg": scenario.take_off_mass_kg,
                           "empty_mass_kg": scenario.empty_mass_kg,
                           "presets": {k: dataclasses.asdict(v) for k, v in _mass_presets().items()}},
                "run_key": run_key(config, launch_time, seed),
                "code_fingerprint": fingerprints(config.tables),
                "versions": versions(), "started_unix": time.time(), "finished_unix": None,
                "decision_names": list(problem.names)}
        if seeded:
            meta["initial_individuals"] = {"source": initial_source, "x": seeded}
        atomic_write(run_json, json.dumps(meta, indent=2) + "\n")
        table = _population_table(problem, pop)
        atomic_write(run_dir / "generations" / "gen_0000.csv", table.to_csv(index=False))
        atomic_write_bytes(checkpoint, pickle.dumps({"algorithm": algo, "population": pop, "generation": 0}))

    dask_bfe.attach(algo, pop, evaluator)  # a resumed checkpoint may hold another session's bfe
    bar = tqdm(total=config.generations, initial=generation, disable=config.quiet, unit="gen",
               desc=f"t0={launch_time:g}s seed={seed}")
    while generation < config.generations:
        pop = algo.evolve(pop)
        if problem_module.INTERRUPTED:
            # the generation in progress was cut short: discard it, the checkpoint on disk stays valid
            bar.close()
            raise Interrupted(f"interrupted: {run_dir} keeps its checkpoint after generation {generation}; "
                              f"continue with: python -m nasp_drake.optimize --resume {config.out}")
        generation += 1
        problem = pop.problem.extract(AscentProblem)
        table = _population_table(problem, pop)
        atomic_write(run_dir / "generations" / f"gen_{generation:04d}.csv", table.to_csv(index=False))
        # keep only the outcomes of the individuals that survive (they are not evaluated again); they
        # travel with the problem inside the population and its checkpoint
        current = _current_results(problem, pop)
        problem.last_results.clear()
        problem.last_results.update(current)
        atomic_write_bytes(checkpoint, pickle.dumps({"algorithm": algo, "population": pop, "generation": generation}))
        ok = feasible(table)
        bar.set_postfix(feasible=f"{len(ok)}/{len(table)}", f1=f"{ok['f1'].min():.4f}" if len(ok) else "-",
                        f2=f"{ok['f2'].min():.4f}" if len(ok) else "-")
        bar.update(1)
    bar.close()
    table = pd.read_csv(run_dir / "generations" / f"gen_{config.generations:04d}.csv")
    finish_run(config, run_dir, table, problem)
    meta = json.loads(run_json.read_text())
    meta["finished_unix"] = time.time()
    atomic_write(run_json, json.dumps(meta, indent=2) + "\n")
    return table


def config_of(meta: dict) -> RunConfig:
    """The RunConfig a run.json records (settings added since it was written take their defaults)."""
    known = {f.name for f in dataclasses.fields(RunConfig)}
    values = {k: v for k, v in meta.get("config", {}).items() if k in known}
    for key in ("seeds", "launch_times"):
        if key in values:
            values[key] = tuple(values[key])
    return RunConfig(**values)


def finish_run(config: RunConfig, run_dir: Path, table: pd.DataFrame, problem):
    """Front (feasible), infeasible individuals, selected individuals with trajectories, and the plots, of the
    final generation ``table`` together with every refinement point of the run (``refine_*.csv``), so that a
    refined run stays whole through a later ``--resume``."""
    from ..simulation.evaluate import evaluate

    names = list(problem.names)
    refined = [pd.read_csv(p).assign(source=p.stem) for p in sorted(run_dir.glob("refine_*.csv"))]
    if refined:
        table = pd.concat([table.assign(source="generation"), *refined], ignore_index=True)
    front = pareto_front(table, names)
    atomic_write(run_dir / "front.csv", front.to_csv(index=False))
    infeasible = distinct(table[table["failed"].astype(bool)], names)
    atomic_write(run_dir / "infeasible.csv", infeasible.to_csv(index=False))
    for old in run_dir.glob("trajectory_*.csv"):  # a resumed run may select other individuals
        old.unlink()
    chosen = select_individuals(table, names)
    if not chosen:
        _say(config, f"{run_dir}: no individual of the final generation is feasible (reaches the target altitude "
                     "within the Table 8.6 limits): front.csv is empty, see infeasible.csv")
    summary = {}
    trajectories = {}
    for name, row in chosen.items():
        if isinstance(row, str):
            summary[name] = {"same_as": row}
            continue
        decision = problem.decision(row[names].to_numpy(dtype=float))
        result = evaluate(decision, problem.scenario, problem.vehicle, trajectory=True, log_every=10)
        trajectories[name] = result.trajectory
        atomic_write(run_dir / f"trajectory_{name}.csv", result.trajectory.to_csv(index=False))
        summary[name] = {"decision": decision.to_dict(), **result.summary()}
    atomic_write(run_dir / "individuals.json", json.dumps(summary, indent=2, default=float) + "\n")
    from . import plots
    gens = [run_dir / "generations" / f"gen_{g:04d}.csv" for g in range(config.generations + 1)]
    plots.run_plots(run_dir, problem.scenario, trajectories, generation_files=[p for p in gens if p.exists()],
                    decision_names=names, lateral=config.lateral)




#: the settings a flag can give (RunConfig field = argparse dest)
_FLAG_KEYS = ("out", "population", "generations", "seeds", "algorithm", "lateral", "launch_times", "bounds",
              "target_raan_deg", "tables", "quiet", "failure_rule", "insertion", "mock_decision_vector", "control_law",
              "mass_preset", "take_off_mass_kg", "empty_mass_kg", "duration_s")


def _mass_presets():
    from ..model.mission import MASS_PRESETS
    return MASS_PRESETS


def run_masses(config: RunConfig) -> tuple[float, float]:
    """(take-off, empty) mass [kg] of a campaign: the preset, with the explicit overrides."""
    from ..model.mission import mass_preset
    preset = mass_preset(config.mass_preset)
    take_off = preset.take_off_mass_kg if config.take_off_mass_kg is None else float(config.take_off_mass_kg)
    empty = preset.empty_mass_kg if config.empty_mass_kg is None else float(config.empty_mass_kg)
    return take_off, empty


#: TOML keys named as their flags (--duration, --launch-time) -> RunConfig fields
TOML_ALIASES = {"duration": "duration_s", "launch_time": "launch_times"}
#: flags of how a campaign runs (where, whether to continue or overwrite), not of what it computes
COMMAND_ONLY_KEYS = ("scheduler", "chunk_size", "concurrent_runs", "overwrite", "thesis_scale", "resume")


def _without_config(args):
    import argparse
    return argparse.Namespace(**{**vars(args), "config": None})


def config_from_args(parser, args) -> tuple[RunConfig, bool]:
    """The campaign's settings (flags over TOML over defaults; a resume: the stored ones, --generations
    and --quiet only); raises OptimizeError with one line for a refusal."""
    values = {}
    resume = args.resume is not None
    if resume:
        conflicting = [f"--{k.replace('_', '-')}" for k in _FLAG_KEYS if k not in ("generations", "quiet")
                       and getattr(args, k) is not None]
        conflicting += [flag for flag, on in (("--config", args.config is not None), ("--overwrite", args.overwrite),
                                              ("--thesis-scale", args.thesis_scale)) if on]
        if conflicting:
            raise OptimizeError(f"--resume continues the stored settings of {args.resume}; {', '.join(conflicting)} "
                                "cannot change them (only --generations N, to extend the run, and --quiet may be "
                                "given); start a new --out for other settings")
        meta_files = sorted(Path(args.resume).glob("t0_*/seed_*/run.json"))
        if not meta_files:
            raise OptimizeError(f"{args.resume} holds no run to resume (no t0_*/seed_*/run.json; a run stopped during "
                                "its first population finished nothing: run the original command again)")
        values = dataclasses.asdict(config_of(json.loads(meta_files[0].read_text())))
        values["out"] = str(args.resume)
        if args.generations is not None:
            values["generations"] = args.generations
        if args.quiet is not None:
            values["quiet"] = args.quiet
    else:
        if args.config is not None:
            try:
                values = tomllib.loads(Path(args.config).read_text())
            except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
                raise OptimizeError(f"cannot read config file {args.config}: {exc}") from None
            # every flag may be written under its own name (underscores for dashes); the RunConfig field names
            # (duration_s, launch_times) are accepted too
            for flag_name, field_name in TOML_ALIASES.items():
                if flag_name in values:
                    if field_name in values:
                        raise OptimizeError(f"{args.config}: give {flag_name} or {field_name}, not both")
                    values[field_name] = values.pop(flag_name)
            for key in COMMAND_ONLY_KEYS:  # how to run, not what: they go to the command's own arguments
                if key in values:
                    value = values.pop(key)
                    if getattr(args, key) in (None, False):
                        setattr(args, key, Path(value) if key == "resume" else value)
            if args.resume is not None:  # resume = "DIR" in the file: the stored settings, as --resume DIR
                extra = sorted(set(values) - {"generations", "quiet"})
                if extra:
                    raise OptimizeError(f"{args.config}: resume continues the stored settings; {', '.join(extra)} "
                                        "cannot change them (only generations and quiet may be given)")
                plain = _without_config(args)
                for key in ("generations", "quiet"):
                    if key in values and getattr(plain, key) is None:
                        setattr(plain, key, values[key])
                return config_from_args(parser, plain)
            known = {f.name for f in dataclasses.fields(RunConfig)}
            unknown = sorted(set(values) - known)
            if unknown:
                accepted = sorted((known - set(TOML_ALIASES.values())) | set(TOML_ALIASES) | set(COMMAND_ONLY_KEYS))
                raise OptimizeError(f"{args.config}: unknown setting(s) {', '.join(unknown)}; accepted: "
                                    f"{', '.join(accepted)}")
            _check_types(values, str(args.config))
            if "launch_times" in values:
                values["launch_times"] = tuple(float(v) for v in values["launch_times"])
            if "seeds" in values:
                values["seeds"] = tuple(values["seeds"])
        for key in _FLAG_KEYS:
            value = getattr(args, key)
            if value is not None:
                values[key] = str(value) if isinstance(value, Path) else (tuple(value) if isinstance(value, list)
                                                                          else value)
        if "out" not in values:
            raise OptimizeError("--out DIR (or --resume DIR) is required")
    config = RunConfig(**values)
    validate_config(config)
    if not resume and "population" not in values and "generations" not in values and not args.thesis_scale:
        # the defaults are the thesis's 300 x 500 per run, tens of CPU-hours: never started by accident
        raise OptimizeError(f"no --population/--generations given: the defaults are the thesis scale "
                            f"({plan_text(config).removeprefix('optimize: ')}); give them (e.g. --population 24 "
                            "--generations 3 for a first look) or add --thesis-scale")
    return config, resume


def _skeletons(root: Path) -> list[Path]:
    """Run folders holding nothing but an empty generations/ folder (a run killed in its first population)."""
    out = []
    for d in root.glob("t0_*/seed_*"):
        entries = list(d.iterdir())
        if all(e.name == "generations" and e.is_dir() and not any(e.iterdir()) for e in entries):
            out.append(d)
    return out


class CampaignLock:
    """An exclusive lock on a campaign folder for the life of one optimize command (a second command on the same
    --out, a concurrent --resume included, is refused instead of interleaving its checkpoints)."""

    def __init__(self, root: Path):
        self.path = Path(root) / ".optimize.lock"
        self._fh = None

    def __enter__(self):
        import fcntl
        self._fh = open(self.path, "a+")
        try:
            fcntl.flock(self._fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._fh.seek(0)
            holder = self._fh.read().strip() or "another process"
            self._fh.close()
            raise OptimizeError(f"--out {self.path.parent} is in use by another optimize command ({holder}); wait "
                                "for it to finish (or stop it), then --resume") from None
        self._fh.seek(0)
        self._fh.truncate()
        self._fh.write(f"pid {os.getpid()}\n")
        self._fh.flush()
        return self

    def __exit__(self, *exc):
        import fcntl
        fcntl.flock(self._fh, fcntl.LOCK_UN)
        self._fh.close()
        return False


def prepare_out(config: RunConfig, resume: bool, overwrite: bool):
    """Check that --out can hold the campaign; refuse to mix with earlier runs (or delete them: --overwrite)."""
    root = Path(config.out)
    if root.exists() and not root.is_dir():
        raise OptimizeError(f"--out {root} is a file, not a folder")
    if root.is_dir():
        # a run killed while it flew its first population left only its folders: nothing of it was finished
        for skeleton in _skeletons(root):
            shutil.rmtree(skeleton)
    if not resume:
        used = [d for _, _, d in run_dirs(config) if d.exists() and any(d.iterdir())]
        others = sorted(p.parent.name + "/" + p.name for p in root.glob("t0_*/seed_*")) if root.is_dir() else []
        if (used or others) and not overwrite:
            raise OptimizeError(f"--out {root} already holds runs ({', '.join(others[:4])}{', ...' if len(others) > 4 else ''}); "
                                "give a new folder, --resume it, or --overwrite to delete them")
        if overwrite and root.is_dir():
            for d in root.glob("t0_*/seed_*"):
                shutil.rmtree(d)
            for d in root.glob("t0_*"):
                if d.is_dir() and not any(d.iterdir()):
                    d.rmdir()
    try:
        root.mkdir(parents=True, exist_ok=True)
        probe = root / ".write_test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise OptimizeError(f"--out {root} cannot be written: {exc.strerror or exc}") from None
