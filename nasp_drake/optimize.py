"""Optimise the ascent with pygmo's MOEA/D: the main job of nasp_drake (thesis chapters 5 and 8).

    python -m nasp_drake.optimize --out runs/opt --population 24 --generations 3          # about a minute
    python -m nasp_drake.optimize --out runs/thesis --population 300 --generations 500 --seeds 100 200 300
    python -m nasp_drake.optimize --out runs/window --lateral --launch-time -7200 -3600 0 3600 7200
    python -m nasp_drake.optimize --resume runs/opt

Every setting is a flag and may come from a TOML file (``--config FILE``, keys = flag names with
underscores); flags given on the command line override the file. Each (launch time, seed) pair
gets a directory ``t0_<t0>s/seed_<seed>/`` with:

- ``run.json``: configuration, seed, target orbit (and how its RAAN was obtained), package
  versions, start and end times;
- ``generations/gen_NNNN.csv``: every generation's population (decision by name, f1, f2,
  termination reason, payload);
- ``checkpoint.pkl``: algorithm and population after the last finished generation (written
  atomically, so a killed run loses at most the generation in progress);
- ``front.csv``: the final non-dominated front; ``individuals.json`` and
  ``trajectory_<name>.csv`` for the individuals of thesis section 8.3.3 (most efficient and most
  accurate among those reaching the target altitude, and the balanced one);
- ``pareto.png``, ``convergence.png``, ``altitude_velocity.png``, ``kepler.png``.

``--algorithm moead`` (default, as the thesis) evaluates one individual at a time;
``--algorithm moead_gen`` is pygmo's generational MOEA/D, which hands each generation to the
problem's ``batch_fitness`` (the fast path on all cores): same decomposition and operators, but
the neighbourhood is updated once per generation instead of after each child, so the two do not
give identical fronts for the same seed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import pickle
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from .vehicle.tables import DEFAULT_TABLE_DIR

THESIS_LAUNCH_TIMES = (0, 600, -600, 1200, -1200, 1800, -1800, 3600, -3600, 7200, -7200)


def _atomic_write_bytes(path: Path, data: bytes):
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _atomic_write_text(path: Path, text: str):
    _atomic_write_bytes(path, text.encode())


def _versions():
    from importlib.metadata import PackageNotFoundError, version
    out = {"python": sys.version.split()[0]}
    for name in ("nasp_drake", "drake", "pygmo", "numba", "numpy", "scipy", "pandas"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def non_dominated(f: np.ndarray) -> np.ndarray:
    """Boolean mask of the non-dominated rows of an (n, 2) objective array (minimisation)."""
    n = f.shape[0]
    mask = np.ones(n, dtype=bool)
    for i in range(n):
        dominated = np.all(f <= f[i], axis=1) & np.any(f < f[i], axis=1)
        if dominated.any():
            mask[i] = False
    return mask


def select_individuals(table: pd.DataFrame) -> dict:
    """Thesis section 8.3.3: among runs that reach the target altitude, the most efficient (lowest
    f1), the most accurate (lowest f2) and the balanced one: the knee of the front, where spending
    more propellant no longer buys accuracy (largest distance below the line joining the two ends)."""
    reached = table[table["termination_reason"] == "target_altitude_reached"]
    if reached.empty:
        return {}
    front = reached[non_dominated(reached[["f1", "f2"]].to_numpy())].sort_values("f1")
    out = {"efficient": front.iloc[0], "accurate": front.sort_values("f2").iloc[0]}
    if len(front) >= 3:
        a = front[["f1", "f2"]].to_numpy()
        p, q = a[0], a[-1]
        d = q - p
        dist = ((a[:, 0] - p[0]) * d[1] - (a[:, 1] - p[1]) * d[0]) / max(np.hypot(*d), 1e-300)
        out["balanced"] = front.iloc[int(np.argmax(dist))]
    else:
        out["balanced"] = front.iloc[len(front) // 2]
    return out


@dataclasses.dataclass
class RunConfig:
    """Settings of one optimisation campaign (all from flags or TOML)."""

    out: str
    population: int = 300
    generations: int = 500
    seeds: tuple = (100,)
    algorithm: str = "moead"
    lateral: bool = False
    launch_times: tuple = (0.0,)
    bounds: str = "table-8.9"
    bound_overrides: dict = dataclasses.field(default_factory=dict)
    target_raan_deg: float | None = None
    tables: str = str(DEFAULT_TABLE_DIR)
    control_law: str = "robust"  # GncSettings.control_law: "robust" (issue 12) or "thesis" (chapter 6 as printed)
    take_off_mass_kg: float | None = None  # None: AscentScenario's default (136,079 kg; thesis Table 8.4: 133,800)
    empty_mass_kg: float | None = None  # None: AscentScenario's default (59,968 kg; thesis Table 5.11: 58,968)
    quiet: bool = False


def _make_algorithm(config: RunConfig, seed: int):
    import pygmo as pg
    neighbours = max(2, min(20, config.population - 1))
    if config.algorithm == "moead":
        return pg.algorithm(pg.moead(gen=1, neighbours=neighbours, seed=seed))
    uda = pg.moead_gen(gen=1, neighbours=neighbours, seed=seed)
    uda.set_bfe(pg.bfe(pg.member_bfe()))
    return pg.algorithm(uda)


def target_raan_from_mock_run(scenario, table_dir) -> float:
    """Thesis section 8.3.1: the RAAN reached at t0 = 0 with the heading guidance on and no deviation
    (here: the centre of Table 8.13), used as the target RAAN of the lateral campaigns [rad]."""
    from .decision import nominal_decision
    from .simulation.evaluate import evaluate
    from .vehicle.data import load_vehicle
    result = evaluate(nominal_decision(lateral=True, delta_i0_deg=0.0), dataclasses.replace(scenario, launch_time_s=0.0),
                      load_vehicle(Path(table_dir)))
    return float(result.kepler_after_circularisation["raan"])


def _current_results(problem, pop) -> dict:
    keys = {np.asarray(x, dtype=float).tobytes() for x in pop.get_x()}
    return {k: v for k, v in problem.last_results.items() if k in keys}


def _population_table(problem, pop) -> pd.DataFrame:
    x, f = pop.get_x(), pop.get_f()
    rows = []
    for xi, fi in zip(x, f):
        r = problem.last_results.get(np.asarray(xi, dtype=float).tobytes())
        row = dict(zip(problem.names, map(float, xi)))
        row.update(f1=float(fi[0]), f2=float(fi[1]),
                   termination_reason=(r.termination_reason if r is not None else "invalid_decision"),
                   payload_kg=(r.payload_kg if r is not None else 0.0),
                   final_altitude_m=(float(np.linalg.norm(r.final_state[0:3])) - 6371e3 if r is not None else float("nan")))
        rows.append(row)
    return pd.DataFrame(rows)


def run_one(config: RunConfig, launch_time: float, seed: int, run_dir: Path, resume=False) -> pd.DataFrame:
    """One MOEA/D run (or its continuation); returns the final population table."""
    import pygmo as pg
    from tqdm import tqdm

    from .gnc.objectives import TargetOrbit
    from .problem import AscentProblem
    from .simulation.evaluate import AscentScenario

    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "generations").mkdir(exist_ok=True)
    run_json = run_dir / "run.json"
    checkpoint = run_dir / "checkpoint.pkl"
    if resume and checkpoint.exists():
        meta = json.loads(run_json.read_text())
        with open(checkpoint, "rb") as fh:
            state = pickle.load(fh)
        algo, pop, generation = state["algorithm"], state["population"], state["generation"]
        problem = pop.problem.extract(AscentProblem)
        target_raan = meta["target_orbit"]["raan_rad"]
    else:
        from .gnc.config import GncSettings
        masses = {k: float(getattr(config, k)) for k in ("take_off_mass_kg", "empty_mass_kg")
                  if getattr(config, k) is not None}
        base = AscentScenario(launch_time_s=float(launch_time), settings=GncSettings(control_law=config.control_law),
                              **masses)
        if config.lateral:
            if config.target_raan_deg is not None:
                target_raan, source = math.radians(config.target_raan_deg), "given (--target-raan-deg)"
            else:
                target_raan = target_raan_from_mock_run(base, config.tables)
                source = "mock run at t0 = 0 with heading guidance (thesis 8.3.1), centre of Table 8.13"
        else:
            target_raan, source = TargetOrbit().raan, "unused (longitudinal)"
        scenario = dataclasses.replace(base, target=TargetOrbit()._replace(raan=target_raan))
        problem_udp = AscentProblem(scenario, lateral=config.lateral, preset=config.bounds,
                                    bound_overrides=config.bound_overrides, table_dir=config.tables)
        prob = pg.problem(problem_udp)
        pop = pg.population(prob, size=config.population, b=pg.bfe(pg.member_bfe()), seed=seed)
        algo = _make_algorithm(config, seed)
        generation = 0
        problem = pop.problem.extract(AscentProblem)
        meta = {"config": dataclasses.asdict(config), "launch_time_s": launch_time, "seed": seed,
                "target_orbit": {**{k: float(v) for k, v in scenario.target._asdict().items()}, "raan_rad": target_raan,
                                 "raan_deg": math.degrees(target_raan), "raan_source": source},
                "versions": _versions(), "started_unix": time.time(), "finished_unix": None,
                "decision_names": list(problem.names)}
        _atomic_write_text(run_json, json.dumps(meta, indent=2) + "\n")
        table = _population_table(problem, pop)
        _atomic_write_text(run_dir / "generations" / "gen_0000.csv", table.to_csv(index=False))
        _atomic_write_bytes(checkpoint, pickle.dumps({"algorithm": algo, "population": pop, "generation": 0}))

    bar = tqdm(total=config.generations, initial=generation, disable=config.quiet, unit="gen",
               desc=f"t0={launch_time:g}s seed={seed}")
    while generation < config.generations:
        pop = algo.evolve(pop)
        generation += 1
        problem = pop.problem.extract(AscentProblem)
        table = _population_table(problem, pop)
        _atomic_write_text(run_dir / "generations" / f"gen_{generation:04d}.csv", table.to_csv(index=False))
        # keep only the outcomes of the individuals that survive (they are not evaluated again); they
        # travel with the problem inside the population and its checkpoint
        current = _current_results(problem, pop)
        problem.last_results.clear()
        problem.last_results.update(current)
        _atomic_write_bytes(checkpoint, pickle.dumps({"algorithm": algo, "population": pop, "generation": generation}))
        bar.set_postfix(f1=f"{table['f1'].min():.4f}", f2=f"{table['f2'].min():.4f}")
        bar.update(1)
    bar.close()
    table = pd.read_csv(run_dir / "generations" / f"gen_{config.generations:04d}.csv")
    finish_run(config, run_dir, table, problem)
    meta = json.loads(run_json.read_text())
    meta["finished_unix"] = time.time()
    _atomic_write_text(run_json, json.dumps(meta, indent=2) + "\n")
    return table


def finish_run(config: RunConfig, run_dir: Path, table: pd.DataFrame, problem):
    """Front, selected individuals with trajectories, and the plots."""
    from .simulation.evaluate import evaluate

    front = table[non_dominated(table[["f1", "f2"]].to_numpy())].sort_values("f1")
    _atomic_write_text(run_dir / "front.csv", front.to_csv(index=False))
    chosen = select_individuals(table)
    summary = {}
    trajectories = {}
    for name, row in chosen.items():
        decision = problem.decision(row[list(problem.names)].to_numpy(dtype=float))
        result = evaluate(decision, problem.scenario, problem.vehicle, trajectory=True, log_every=10)
        trajectories[name] = result.trajectory
        _atomic_write_text(run_dir / f"trajectory_{name}.csv", result.trajectory.to_csv(index=False))
        summary[name] = {"decision": decision.to_dict(), **result.summary()}
    _atomic_write_text(run_dir / "individuals.json", json.dumps(summary, indent=2, default=float) + "\n")
    from . import plots
    plots.run_plots(run_dir, problem.scenario, trajectories)


def _parse(argv):
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.optimize", description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", type=Path, help="TOML file with any of these settings (flags override it)")
    parser.add_argument("--out", type=Path, help="campaign directory")
    parser.add_argument("--resume", type=Path, help="continue the campaign in this directory")
    parser.add_argument("--population", type=int, help="population size (thesis: 300)")
    parser.add_argument("--generations", type=int, help="number of generations (thesis: 500)")
    parser.add_argument("--seeds", type=int, nargs="+", help="seeds (thesis: 100 200 300)")
    parser.add_argument("--algorithm", choices=("moead", "moead_gen"), help="pygmo algorithm (default moead)")
    parser.add_argument("--lateral", action="store_true", default=None, help="optimise the lateral parameters too")
    parser.add_argument("--launch-time", type=float, nargs="+", dest="launch_times",
                        help=f"launch time(s) t0 [s] (thesis Table 8.10: {' '.join(map(str, THESIS_LAUNCH_TIMES))})")
    parser.add_argument("--bounds", help="bounds preset: table-8.7, table-8.9 (default) or table-8.13")
    parser.add_argument("--target-raan-deg", type=float, help="target RAAN [deg] (default: from the t0 = 0 mock run)")
    parser.add_argument("--tables", help="directory of the vehicle tables")
    parser.add_argument("--control-law", choices=("robust", "thesis"),
                        help="G&C laws: robust (default, issue 12) or thesis (chapter 6 as printed)")
    parser.add_argument("--take-off-mass-kg", type=float, help="take-off mass [kg] (default 136079; thesis 133800)")
    parser.add_argument("--empty-mass-kg", type=float, help="empty mass [kg] (default 59968; thesis 58968)")
    parser.add_argument("--quiet", action="store_true", default=None, help="no progress bars")
    return parser, parser.parse_args(argv)


def config_from_args(parser, args) -> tuple[RunConfig, bool]:
    values = {}
    resume = args.resume is not None
    if resume:
        meta_files = sorted(Path(args.resume).glob("t0_*/seed_*/run.json"))
        if not meta_files:
            parser.exit(2, f"error: {args.resume} holds no run to resume (no t0_*/seed_*/run.json)\n")
        values = json.loads(meta_files[0].read_text())["config"]
        values["seeds"] = tuple(values["seeds"])
        values["launch_times"] = tuple(values["launch_times"])
    elif args.config is not None:
        try:
            values = tomllib.loads(Path(args.config).read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            parser.exit(2, f"error: cannot read config file {args.config}: {exc}\n")
        known = {f.name for f in dataclasses.fields(RunConfig)}
        unknown = sorted(set(values) - known)
        if unknown:
            parser.exit(2, f"error: {args.config}: unknown setting(s) {', '.join(unknown)}; accepted: "
                        f"{', '.join(sorted(known))}\n")
    for key in ("out", "population", "generations", "seeds", "algorithm", "lateral", "launch_times", "bounds",
                "target_raan_deg", "tables", "quiet", "control_law", "take_off_mass_kg", "empty_mass_kg"):
        value = getattr(args, key)
        if value is not None and not (resume and key not in ("quiet",)):
            values[key] = str(value) if isinstance(value, Path) else (tuple(value) if isinstance(value, list) else value)
    if resume:
        values["out"] = str(args.resume)
    if "out" not in values:
        parser.exit(2, "error: --out DIR (or --resume DIR) is required\n")
    config = RunConfig(**values)
    if config.population < 5:
        parser.exit(2, f"error: --population must be at least 5 (MOEA/D neighbourhoods), got {config.population}\n")
    if config.generations < 1:
        parser.exit(2, f"error: --generations must be at least 1, got {config.generations}\n")
    if config.control_law not in ("robust", "thesis"):
        parser.exit(2, f"error: control_law must be robust or thesis, got {config.control_law!r}\n")
    for key in ("take_off_mass_kg", "empty_mass_kg"):
        value = getattr(config, key)
        if value is not None and not (math.isfinite(value) and value > 0.0):
            parser.exit(2, f"error: {key} must be a positive number of kg, got {value!r}\n")
    from .simulation.evaluate import AscentScenario
    default = AscentScenario()
    take_off = default.take_off_mass_kg if config.take_off_mass_kg is None else config.take_off_mass_kg
    if take_off <= (default.empty_mass_kg if config.empty_mass_kg is None else config.empty_mass_kg):
        parser.exit(2, "error: take_off_mass_kg must exceed empty_mass_kg\n")
    if config.algorithm not in ("moead", "moead_gen"):
        parser.exit(2, f"error: algorithm must be moead or moead_gen, got {config.algorithm!r}\n")
    from .problem import BOUND_PRESETS, resolve_bounds
    try:
        resolve_bounds(config.bounds, config.lateral, config.bound_overrides)
    except ValueError as exc:
        parser.exit(2, f"error: {exc}\n")
    return config, resume


def main(argv=None):
    parser, args = _parse(argv)
    config, resume = config_from_args(parser, args)
    root = Path(config.out)
    root.mkdir(parents=True, exist_ok=True)
    for t0 in config.launch_times:
        for seed in config.seeds:
            run_dir = root / f"t0_{t0:g}s" / f"seed_{seed}"
            table = run_one(config, t0, seed, run_dir, resume=resume)
            if not config.quiet:
                reached = (table["termination_reason"] == "target_altitude_reached").sum()
                print(f"{run_dir}: best f1 {table['f1'].min():.4f}, best f2 {table['f2'].min():.4f}, "
                      f"{reached}/{len(table)} reach 120 km")
    return 0


if __name__ == "__main__":
    sys.exit(main())
