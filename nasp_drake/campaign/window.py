"""The launch-window campaign by continuation (thesis chapter 8, Tables 8.10 and 8.15): one command over a TOML.

    python -m nasp_drake.window --config results/launch_window/window.toml --out runs/window
    python -m nasp_drake.window --config ... --out runs/window --scheduler local:3    # one seed's chain a worker

Each optimiser seed is one independent chain of launch times, built outward from t0 = 0 (0, +-600, +-1200, ...).
At each launch time of a chain:

1. **global search**: the run's MOEA/D (nasp_drake.optimize, the thesis's method, its settings from the TOML);
   its initial population holds, besides its random individuals, the accurate ascents (within the tolerances)
   of the chain's inner neighbour (the launch time next closer to 0 on the same side), so the family of
   ascents continues across launch times;
2. **Sobol sample** of the thesis's refined box (Tables 8.13-8.14; nasp_drake.refine), scrambled by a seed drawn
   from the refinement's seed, the run's seed and its launch time;
3. **local search** (nasp_drake.campaign.local): the most payload to the exact target orbit within the node and
   inclination tolerances and the apogee guard, from the inner neighbour's selection (or, where it found none,
   the next one in) and from the run's own ``local_starts`` best points (``root_starts`` at t0 = 0). Flown at
   this launch time, another launch time's ascent misses the node by what the Earth turned in between: a
   predictor moves its lateral parameters onto the node first (local.correct_node), then the search goes on;
4. after the outward pass, an **inward pass** from the ends toward 0: each launch time that has an outer neighbour
   is searched again from that neighbour's selection (t0 = 0 from both of its neighbours' selections, last), so
   each launch time is reached from both sides where both exist;
5. with ``outward_budget`` > 0, a **second outward pass**: each launch time but 0, outward from 0, is searched again
   from its inner neighbour's selection as the inward pass left it, so that a better family found farther in
   travels back out.
6. with ``mirror_budget`` > 0, a **mirror pass**: each launch time but 0, outward from 0, is searched again from the
   same seed's selection at the opposite launch time -t0 with its initial inclination deviation reversed (a launch
   earlier by t moves the node the other way by as much), node predicted first, and from its inner neighbour's
   selection where the mirror pass moved that one, so a family one side of the window found travels to the other.

With ``select_with_guard`` an ascent counts as accurate only with the apogee guard met as well (its apogee at
least ``apogee_guard_km`` above 120 km at the crossing), for the selection, the continuation starts and the seeded
population alike: the local search keeps that guard, and a selection without it sits on the edge where the
ascent stops reaching 120 km.

The selection of a launch time and seed is its feasible ascent (strict rule) with the most exact-orbit payload
within the tolerances. Every stage writes its result as it finishes (generation files and checkpoint, then
``refine_sobol.csv``, ``refine_local.csv``, ``refine_inward.csv``, ``refine_outward.csv``, ``refine_mirror.csv``; a
local search in flight keeps its flown points in ``*.partial.csv``), so the same command continues an interrupted
campaign where it stopped.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from ..runtime.records import atomic_write
from .local import METHODS, SmoothTarget, local_search, merit
from .pareto import feasible_mask

#: the stages of a run after its global search, each written as refine_<stage>.csv (the committed campaign keeps
#: all but the Sobol sample gzipped: results/launch_window/rerun.sh); the order readers list them in
REFINE_STAGES = ("local", "sobol", "inward", "outward", "mirror")

#: ascents per second on this project's 2-core development machine in a campaign of this kind (measured by the
#: committed campaign, results/launch_window/README.md), for the projected finish printed at the start
ASCENTS_PER_SECOND_2_CORES = 10.0


class WindowError(ValueError):
    """A refusal of the window command: one line for the user."""


@dataclasses.dataclass(frozen=True)
class WindowSettings:
    """The [window] table of the TOML: what the campaign does after each global search."""

    sobol: int = 64  # Sobol points per launch time and seed (0: none)
    local_method: str = "slsqp"  # nasp_drake.campaign.local.METHODS
    local_budget: int = 300  # ascents per local start
    local_starts: int = 1  # of the run's own points, besides the continuation start
    root_starts: int = 3  # of the run's own points at t0 = 0, the root of every chain (no continuation start)
    inward_budget: int = 150  # ascents of the inward pass's local search
    continuation: bool = True
    seed_population: int = 6  # at most this many of the inner neighbour's accurate ascents join the population
    node_tolerance_deg: float = 0.25
    inclination_tolerance_deg: float = 0.1
    apogee_guard_km: float = 1.0
    refine_seed: int = 2022
    #: ascents of the second outward pass's local search (0: none): after the inward pass, each launch time but 0 is
    #: searched again, outward from 0, from its inner neighbour's selection as the inward pass left it
    outward_budget: int = 0
    #: ascents of the mirror pass's local searches (0: none): after the second outward pass, each launch time but 0,
    #: outward from 0, is searched again from the same seed's selection at the opposite launch time (-t0) with its
    #: initial inclination deviation delta_i0 reversed, and from its inner neighbour's selection where the mirror pass
    #: moved that one
    mirror_budget: int = 0
    #: whether an ascent counts as accurate (selection, continuation starts, seeded population) only with its apogee
    #: at least apogee_guard_km above 120 km at the crossing, the guard the local search keeps (off the cliff)
    select_with_guard: bool = False

    def check(self):
        ints = {"sobol": (0, 100_000), "local_budget": (1, 1_000_000), "local_starts": (0, 100), "root_starts": (1, 100),
                "inward_budget": (0, 1_000_000), "seed_population": (0, 100_000), "refine_seed": (0, 2**32 - 1),
                "outward_budget": (0, 1_000_000), "mirror_budget": (0, 1_000_000)}
        for name, (lo, hi) in ints.items():
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi):
                raise WindowError(f"[window] {name} = {v!r} must be a whole number in [{lo}, {hi}]")
        if self.local_method not in METHODS:
            raise WindowError(f"[window] local_method = {self.local_method!r}; accepted: {', '.join(METHODS)}")
        for name in ("continuation", "select_with_guard"):
            if not isinstance(getattr(self, name), bool):
                raise WindowError(f"[window] {name} = {getattr(self, name)!r} must be true or false")
        for name, (lo, hi) in {"node_tolerance_deg": (0.0, 180.0), "inclination_tolerance_deg": (0.0, 180.0),
                               "apogee_guard_km": (0.0, 100.0)}.items():
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and lo <= v <= hi
                    and (name == "apogee_guard_km" or v > 0.0)):
                raise WindowError(f"[window] {name} = {v!r} must be a number in {'[' if name == 'apogee_guard_km' else '('}"
                                  f"{lo:g}, {hi:g}]")

    def target(self, lateral: bool) -> SmoothTarget:
        return SmoothTarget(self.node_tolerance_deg, self.inclination_tolerance_deg, self.apogee_guard_km, lateral)


def load_config(path: Path, out: str | None = None):
    """(RunConfig, WindowSettings) of a window TOML: the optimiser's settings at the top level (as
    ``python -m nasp_drake.optimize --config``), the campaign's own in its [window] table."""
    from .optimizer import OptimizeError, RunConfig, _check_types, validate_config

    try:
        values = tomllib.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise WindowError(f"cannot read config file {path}: {exc}") from None
    window = values.pop("window", {})
    if not isinstance(window, dict):
        raise WindowError(f"{path}: window must be a table ([window])")
    known = {f.name for f in dataclasses.fields(WindowSettings)}
    unknown = sorted(set(window) - known)
    if unknown:
        raise WindowError(f"{path}: unknown [window] setting(s) {', '.join(unknown)}; accepted: {', '.join(sorted(known))}")
    settings = WindowSettings(**window)
    settings.check()
    fields = {f.name for f in dataclasses.fields(RunConfig)}
    unknown = sorted(set(values) - fields)
    if unknown:
        raise WindowError(f"{path}: unknown setting(s) {', '.join(unknown)}; accepted: [window] and {', '.join(sorted(fields))}")
    if out is not None:
        values["out"] = str(out)
    if "out" not in values:
        raise WindowError("--out DIR is required (or out = \"DIR\" in the file)")
    try:
        _check_types(values, str(path))
        for key in ("launch_times", "seeds"):
            if key in values:
                values[key] = tuple(float(v) if key == "launch_times" else v for v in values[key])
        config = RunConfig(**values)
        validate_config(config)
    except OptimizeError as exc:
        raise WindowError(str(exc)) from None
    if not config.lateral:
        raise WindowError(f"{path}: a launch-window campaign needs lateral = true (the node moves with the launch time)")
    if 0.0 not in config.launch_times:
        raise WindowError(f"{path}: launch_times must include 0 (the chains are built outward from t0 = 0)")
    return config, settings


def outward_order(launch_times) -> list[float]:
    """0, then outward alternating sides: 0, 600, -600, 1200, -1200, ..."""
    return sorted({float(t) for t in launch_times}, key=lambda t: (abs(t), t < 0))


def inner_neighbour(t0: float, launch_times) -> float | None:
    """The launch time next closer to 0 on the same side (0 for the first on each side); None for 0."""
    if t0 == 0.0:
        return None
    side = [t for t in launch_times if (t > 0) == (t0 > 0) and abs(t) < abs(t0)] + [0.0]
    return max(side, key=abs)


def outer_neighbours(t0: float, launch_times) -> list[float]:
    """The launch times next farther from 0 on the same side (none at the ends); for 0 the first on each side."""
    if t0 == 0.0:
        pos, neg = [t for t in launch_times if t > 0], [t for t in launch_times if t < 0]
        return ([min(pos)] if pos else []) + ([max(neg)] if neg else [])
    side = [t for t in launch_times if (t > 0) == (t0 > 0) and abs(t) > abs(t0)]
    return [min(side, key=abs)] if side else []


def run_dir(root: Path, t0: float, seed: int) -> Path:
    return Path(root) / f"t0_{t0:g}s" / f"seed_{seed}"


def _limits(problem):
    from ..outcome.objectives import AXIAL_LOAD_LIMIT_G0

    s = problem.scenario.settings
    return (s.dynamic_pressure_limit, s.heat_flux_limit, AXIAL_LOAD_LIMIT_G0)


def flown_points(directory: Path) -> pd.DataFrame:
    """Every ascent a run directory holds (all generations, refinement and local searches), with ``stage``."""
    directory = Path(directory)
    parts = [pd.read_csv(g).assign(stage=g.stem) for g in sorted((directory / "generations").glob("gen_*.csv"))]
    # refine_*.csv.gz: the committed copies of the local searches' logs (results/launch_window/rerun.sh)
    logs = sorted(directory.glob("refine_*.csv")) + sorted(directory.glob("refine_*.csv.gz"))
    parts += [pd.read_csv(p).assign(stage=p.name.split(".")[0]) for p in logs if ".partial." not in p.name]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def within_tolerances(table: pd.DataFrame, settings: WindowSettings, lateral=True) -> np.ndarray:
    if table.empty or "node_error_deg" not in table:
        return np.zeros(len(table), dtype=bool)
    ok = feasible_mask(table) & (table["inclination_error_deg"].abs() <= settings.inclination_tolerance_deg).to_numpy()
    if lateral:
        ok &= (table["node_error_deg"].abs() <= settings.node_tolerance_deg).to_numpy()
    if settings.select_with_guard:
        margin = table["apogee_margin_m"].to_numpy(dtype=float) if "apogee_margin_m" in table else np.full(len(table), np.nan)
        ok &= np.nan_to_num(margin, nan=-np.inf) >= settings.apogee_guard_km * 1e3
    return ok


def selection(directory: Path, names, settings: WindowSettings):
    """The run's selection: its feasible ascent with the most exact-orbit payload within the tolerances (and the
    apogee guard with ``select_with_guard``); None if there is none."""
    table = flown_points(directory)
    if table.empty:
        return None
    ok = table[within_tolerances(table, settings)]
    if ok.empty:
        return None
    return ok.loc[ok["exact_orbit_payload_kg"].idxmax()]


def accurate_points(directory: Path, names, settings: WindowSettings, k: int) -> np.ndarray:
    """Up to k distinct accurate ascents of a run, the most exact-orbit payload first."""
    table = flown_points(directory)
    if table.empty:
        return np.zeros((0, len(names)))
    ok = table[within_tolerances(table, settings)].sort_values("exact_orbit_payload_kg", ascending=False)
    return ok.drop_duplicates(subset=list(names))[list(names)].to_numpy(dtype=float)[:k]


def own_starts(table: pd.DataFrame, names, problem, settings: WindowSettings, k: int) -> np.ndarray:
    """The k best distinct points of a run by the local search's merit (payload within the constraints first)."""
    if k <= 0 or table.empty:
        return np.zeros((0, len(names)))
    table = table.drop_duplicates(subset=list(names)).reset_index(drop=True)
    m = merit(table, settings.target(problem.lateral), _limits(problem))
    order = np.argsort(m, kind="stable")
    return table.iloc[order[:k]][list(names)].to_numpy(dtype=float)


def _search(problem, directory: Path, name: str, starts, budget: int, settings: WindowSettings, key: str,
            seed: int, predict=()) -> pd.DataFrame:
    """Local searches from each start (rows), written to ``refine_<name>.csv``; resumable through a memo.
    ``predict[i]``: start i is another launch time's ascent: its node is corrected first (local.correct_node)."""
    from .refine import LocalMemo, local_box

    memo = LocalMemo(problem, directory / f"refine_{name}.partial.csv", key)
    lower, upper = local_box(problem)
    logs = []
    for i, x0 in enumerate(starts):
        r = local_search(problem, x0, lower, upper, method=settings.local_method, budget=budget,
                         target=settings.target(problem.lateral), seed=seed + i, evaluate=memo.evaluate,
                         predict_node=bool(predict[i]) if i < len(predict) else False)
        logs.append(r.log.assign(local_start=i))
    (directory / f"refine_{name}.partial.csv").unlink(missing_ok=True)
    if not logs:  # nothing to start from (no neighbour's selection): recorded, so that a rerun does not ask again
        atomic_write(directory / f"refine_{name}.none", "no start: the launch time it starts from has no selection\n")
        return pd.DataFrame()
    table = pd.concat(logs, ignore_index=True)
    atomic_write(directory / f"refine_{name}.csv", table.to_csv(index=False))
    return table


def _done(directory: Path, name: str) -> bool:
    return (directory / f"refine_{name}.csv").exists() or (directory / f"refine_{name}.none").exists()


def _finish(config, directory: Path, problem):
    from .optimizer import config_of, finish_run
    from .refine import merge_front

    meta = json.loads((directory / "run.json").read_text())
    last = sorted((directory / "generations").glob("gen_*.csv"))[-1]
    merge_front(directory, problem.names)
    finish_run(dataclasses.replace(config_of(meta), quiet=True), directory, pd.read_csv(last), problem)


def _inner_selection(root: Path, t0: float, times, seed: int, problem, settings: WindowSettings) -> list:
    """[the selection of the nearest launch time toward 0 that has one] (the inner neighbour, or the next one in
    where the neighbour found none), in the problem's layout; [] if none has."""
    inner_t = inner_neighbour(t0, times)
    while inner_t is not None:
        chosen = selection(run_dir(root, inner_t, seed), problem.names, settings)
        if chosen is not None:
            return [chosen[list(problem.names)].to_numpy(dtype=float)]
        inner_t = inner_neighbour(inner_t, times)
    return []


def _mirror_start(root: Path, t0: float, times, seed: int, problem, settings: WindowSettings) -> list:
    """[the same seed's selection at -t0 with delta_i0 reversed] in the problem's layout; [] where -t0 is not a launch
    time of the campaign or has no selection. A launch earlier by t needs the node moved the other way by what the
    Earth turns in t (thesis 8.3.2): the opposite initial inclination deviation of eq. 5.26, the same longitudinal
    ascent and sigmoid shape (b, x_1/2). It is not exact (the Earth's rotation adds to a heading north of the target
    and takes from one south of it): the node predictor (local.correct_node) moves it onto the node first."""
    if -t0 not in [float(t) for t in times] or "delta_i0_deg" not in problem.names:
        return []
    chosen = selection(run_dir(root, -t0, seed), problem.names, settings)
    if chosen is None:
        return []
    x = chosen[list(problem.names)].to_numpy(dtype=float).copy()
    x[list(problem.names).index("delta_i0_deg")] *= -1.0
    return [x]


def _search_again(config, problem, directory: Path, name: str, starts, budget: int, settings: WindowSettings,
                  seed: int, tick, what: str):
    """A later pass's local searches from other launch times' selections (their nodes predicted first)."""
    key = json.loads((directory / "run.json").read_text())["run_key"]
    table = _search(problem, directory, name, starts, budget, settings, f"{key}:{name}", seed=seed,
                    predict=[True] * len(starts))
    if not table.empty:
        _finish(config, directory, problem)
    tick(len(table), what)


def planned_ascents(config, settings: WindowSettings) -> int:
    """Upper bound on the ascents of the whole campaign (the local searches may stop before their budget)."""
    times = outward_order(config.launch_times)
    starts = settings.local_starts + (1 if settings.continuation else 0)
    per_run = (config.population * (config.generations + 1) + settings.sobol + starts * settings.local_budget
               + settings.seed_population)
    root = config.population * (config.generations + 1) + settings.sobol + settings.root_starts * settings.local_budget
    inward = sum(len(outer_neighbours(t, times)) for t in times) * settings.inward_budget
    outward = (len(times) - 1) * settings.outward_budget
    mirror = (len(times) - 1) * 2 * settings.mirror_budget
    return len(config.seeds) * ((len(times) - 1) * per_run + root
                                + (inward + outward + mirror if settings.continuation else 0))


def run_chain(config, settings: WindowSettings, seed: int, progress=None, say=print) -> list[dict]:
    """One seed's chain of launch times (module docstring); returns one summary row per launch time."""
    from .optimizer import run_one
    from .refine import load_problem, refine_run

    root = Path(config.out)
    times = outward_order(config.launch_times)

    def tick(n, what):
        if progress is not None:
            progress(n, what)

    for t0 in times:
        directory = run_dir(root, t0, seed)
        gens = config.generations
        finished = (directory / "generations" / f"gen_{gens:04d}.csv").exists() and (directory / "front.csv").exists()
        inner = inner_neighbour(t0, times)
        seeds_x = None
        if settings.continuation and inner is not None:
            inner_dir = run_dir(root, inner, seed)
            if (inner_dir / "run.json").exists():
                names = json.loads((inner_dir / "run.json").read_text())["decision_names"]
                seeds_x = accurate_points(inner_dir, names, settings, settings.seed_population)
        if not finished:
            resume = (directory / "checkpoint.pkl").exists()
            run_one(dataclasses.replace(config, quiet=True), t0, seed, directory, resume=resume,
                    initial_x=seeds_x if not resume else None,
                    initial_source=f"accurate ascents of t0 = {inner:g} s, seed {seed}" if inner is not None else "")
            tick(config.population * (gens + 1) + (0 if seeds_x is None else len(seeds_x)), f"t0={t0:g}s seed={seed} global")
        problem = load_problem(directory)
        key = json.loads((directory / "run.json").read_text())["run_key"]
        if settings.sobol and not (directory / "refine_sobol.csv").exists():
            refine_run(directory, sobol=settings.sobol, local=0, box="thesis", seed=settings.refine_seed, quiet=True)
            tick(settings.sobol, f"t0={t0:g}s seed={seed} Sobol")
        if not _done(directory, "local"):
            # the continuation start: the selection of the nearest launch time toward 0 that has one (the inner
            # neighbour, or the next one in where the neighbour found none)
            starts = _inner_selection(root, t0, times, seed, problem, settings) if settings.continuation else []
            n_continuation = len(starts)
            # t0 = 0 (the root of the chain) has root_starts of its own; elsewhere, without a continuation start,
            # the run's own best point next in line takes its place
            k = (settings.root_starts if t0 == 0.0 else
                 settings.local_starts + (1 if settings.continuation and not starts else 0))
            own = own_starts(flown_points(directory), problem.names, problem, settings, k)
            starts += list(own)
            table = _search(problem, directory, "local", starts, settings.local_budget, settings, key + ":local",
                            seed=int(seed), predict=[True] * n_continuation)
            _finish(config, directory, problem)
            tick(len(table), f"t0={t0:g}s seed={seed} local")
    if settings.continuation and settings.inward_budget > 0:
        for t0 in reversed(times):  # from the ends inward; t0 = 0 last, from both sides
            outer = outer_neighbours(t0, times)
            directory = run_dir(root, t0, seed)
            if not outer or _done(directory, "inward"):
                continue
            problem = load_problem(directory)
            starts = []
            for o in outer:
                chosen = selection(run_dir(root, o, seed), problem.names, settings)
                if chosen is not None:
                    starts.append(chosen[list(problem.names)].to_numpy(dtype=float))
            _search_again(config, problem, directory, "inward", starts, settings.inward_budget, settings,
                          int(seed) + 1000, tick, f"t0={t0:g}s seed={seed} inward")
    if settings.continuation and settings.outward_budget > 0:
        for t0 in times[1:]:  # outward again from 0: what the inward pass found travels back out
            directory = run_dir(root, t0, seed)
            if _done(directory, "outward"):
                continue
            problem = load_problem(directory)
            _search_again(config, problem, directory, "outward", _inner_selection(root, t0, times, seed, problem, settings),
                          settings.outward_budget, settings, int(seed) + 2000, tick, f"t0={t0:g}s seed={seed} outward")
    if settings.continuation and settings.mirror_budget > 0:
        for t0 in times[1:]:  # outward from 0: -t0 before t0 is searched, so a find travels to both sides
            directory = run_dir(root, t0, seed)
            if _done(directory, "mirror"):
                continue
            problem = load_problem(directory)
            starts = _mirror_start(root, t0, times, seed, problem, settings)
            inner = inner_neighbour(t0, times)
            if inner is not None and inner != 0.0:
                moved = selection(run_dir(root, inner, seed), problem.names, settings)
                if moved is not None and moved["stage"] == "refine_mirror":  # the mirror pass moved it: carry it out
                    starts.append(moved[list(problem.names)].to_numpy(dtype=float))
            _search_again(config, problem, directory, "mirror", starts, settings.mirror_budget, settings,
                          int(seed) + 3000, tick, f"t0={t0:g}s seed={seed} mirror")
    return [summary_row(run_dir(root, t0, seed), t0, seed, settings) for t0 in times]


def ascents_flown(directory: Path) -> int:
    """Ascents a run flew: its initial population and each generation's offspring (pygmo's evolve evaluates a
    population's worth per generation), the continuation individuals, the Sobol sample and the local searches."""
    meta = json.loads((Path(directory) / "run.json").read_text())
    cfg = meta["config"]
    gens = len(list((Path(directory) / "generations").glob("gen_*.csv")))
    n = cfg["population"] * gens + len(meta.get("initial_individuals", {}).get("x", []))
    for p in list(Path(directory).glob("refine_*.csv")) + list(Path(directory).glob("refine_*.csv.gz")):
        if ".partial." not in p.name:
            n += len(pd.read_csv(p, usecols=[0]))
    return int(n)


def summary_row(directory: Path, t0: float, seed: int, settings: WindowSettings) -> dict:
    """One row of seeds.csv (without the decision vector, added by the report)."""
    meta = json.loads((Path(directory) / "run.json").read_text())
    names = meta["decision_names"]
    chosen = selection(directory, names, settings)
    row = {"launch_time_s": float(t0), "seed": int(seed), "payload_kg": math.nan, "exact_orbit_payload_kg": math.nan,
           "payload_thesis_insertion_kg": math.nan, "node_error_deg": math.nan, "inclination_error_deg": math.nan,
           "perigee_km": math.nan, "apogee_margin_km": math.nan, "target_raan_deg": float(meta["target_orbit"]["raan_deg"]),
           "ascents_flown": ascents_flown(directory), "found_in": ""}
    if chosen is not None:
        row.update(payload_kg=float(chosen["payload_kg"]), exact_orbit_payload_kg=float(chosen["exact_orbit_payload_kg"]),
                   payload_thesis_insertion_kg=float(chosen.get("payload_thesis_insertion_kg", math.nan)),
                   node_error_deg=float(chosen["node_error_deg"]), inclination_error_deg=float(chosen["inclination_error_deg"]),
                   perigee_km=float(chosen["perigee_altitude_m"]) / 1e3, apogee_margin_km=float(chosen["apogee_margin_m"]) / 1e3,
                   found_in=str(chosen["stage"]))
        row.update({n: float(chosen[n]) for n in names})
    return row


def _identity(config, settings: WindowSettings) -> dict:
    """What a campaign directory's results depend on (not how it is run: out, quiet)."""
    c = {k: v for k, v in dataclasses.asdict(config).items() if k not in ("out", "quiet")}
    # settings added later count only where they are not at their default (what they do was not done before them),
    # so a campaign made before them is still the same campaign
    w = {k: v for k, v in dataclasses.asdict(settings).items() if not (k in _LATER and v == _LATER[k])}
    return json.loads(json.dumps({"config": c, "window": w}, default=str))


#: [window] settings added after campaigns were made, with the default that does what was done before them
_LATER = {"outward_budget": 0, "select_with_guard": False, "mirror_budget": 0}


def check_same_campaign(root: Path, config, settings: WindowSettings):
    """A directory holding a campaign of other settings is refused (its finished stages would be mixed in)."""
    path = Path(root) / "window.toml.json"
    if path.exists():
        stored = json.loads(path.read_text())
        now = _identity(config, settings)
        if stored != now:
            diff = sorted({f"{part}.{k}" for part in ("config", "window") for k in set(stored.get(part, {})) | set(now[part])
                           if stored.get(part, {}).get(k) != now[part].get(k)})
            raise WindowError(f"{root} holds a campaign of other settings ({', '.join(diff)}); continue it with its own "
                              "TOML, or give a new --out, or --overwrite to start again")


def _chain_job(job: dict) -> list[dict]:
    """One seed's chain in a worker process (the --scheduler path)."""
    return run_chain(job["config"], job["settings"], job["seed"], progress=None, say=lambda *a, **k: None)


def run_window(config, settings: WindowSettings, scheduler: str | None = None, quiet: bool = False) -> pd.DataFrame:
    """Every seed's chain (here one after another, or one a worker on a Dask cluster); returns seeds.csv's rows."""
    from tqdm import tqdm

    root = Path(config.out)
    check_same_campaign(root, config, settings)
    root.mkdir(parents=True, exist_ok=True)
    atomic_write(root / "window.toml.json", json.dumps(_identity(config, settings), indent=1, default=str) + "\n")
    total = planned_ascents(config, settings)
    import os
    cores = os.cpu_count() or 1
    rate = ASCENTS_PER_SECOND_2_CORES * cores / 2.0
    eta = time.time() + total / rate
    if not quiet:
        print(f"window: {len(config.launch_times)} launch times x {len(config.seeds)} seeds, at most {total:,} ascents; "
              f"at about {rate:.0f} ascents/s on {cores} cores the projected finish is "
              f"{time.strftime('%H:%M', time.localtime(eta))} ({total / rate / 60:.0f} min; the bar refines it)", flush=True)
    rows = []
    start = time.time()
    load_at_start = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    if scheduler is None:
        with tqdm(total=total, disable=quiet, unit="ascent", desc="window") as bar:
            def progress(n, what):
                bar.set_postfix_str(what)
                bar.update(n)
            for seed in config.seeds:
                rows += run_chain(config, settings, int(seed), progress=progress)
    else:
        from ..runtime.executor import make_executor
        executor = make_executor(scheduler)
        jobs = [{"config": config, "settings": settings, "seed": int(s)} for s in config.seeds]
        try:
            with tqdm(total=len(jobs), disable=quiet, unit="chain", desc="window") as bar:
                for i, outcome in executor.map_unordered(_chain_job, jobs):
                    if isinstance(outcome, Exception):
                        print(f"seed {jobs[i]['seed']}: failed: {type(outcome).__name__}: {outcome}; the same command "
                              "continues it", flush=True)
                        continue
                    rows += outcome
                    bar.update(1)
        finally:
            close = getattr(executor, "close", None)
            if close is not None:
                close()
    table = pd.DataFrame(rows).sort_values(["launch_time_s", "seed"]).reset_index(drop=True)
    # the wall time of every invocation that worked on this campaign (a continued campaign adds its own)
    previous = json.loads((root / "window.json").read_text()) if (root / "window.json").exists() else {}
    sessions = previous.get("sessions", []) + [{"started_unix": start, "wall_s": time.time() - start,
                                                "load_average_at_start": load_at_start}]
    meta = {"settings": dataclasses.asdict(settings), "config": dataclasses.asdict(config),
            "wall_s": sum(s["wall_s"] for s in sessions), "sessions": sessions, "finished_unix": time.time()}
    atomic_write(root / "window.json", json.dumps(meta, indent=1, default=str) + "\n")
    atomic_write(root / "seeds.csv", table.to_csv(index=False))
    return table
