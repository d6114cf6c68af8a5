"""Optimise the ascent with pygmo's MOEA/D: the main job of nasp_drake (thesis chapters 5 and 8).

    python -m nasp_drake.optimize --out runs/opt --population 24 --generations 3          # about a minute
    python -m nasp_drake.optimize --out runs/thesis --population 300 --generations 500 --seeds 100 200 300
    python -m nasp_drake.optimize --out runs/window --lateral --launch-time -7200 -3600 0 3600 7200 --thesis-scale
    python -m nasp_drake.optimize --resume runs/opt                       # continue an interrupted campaign
    python -m nasp_drake.optimize --resume runs/opt --generations 10      # extend a finished one to 10

Without --population and --generations the thesis scale (300 x 500 per seed and launch time, tens
of CPU-hours) is refused unless --thesis-scale says it is meant; every run first prints what it will
do. An --out that already holds runs is refused unless --overwrite (which deletes those runs) or
--resume. Ctrl-C stops within about one ascent, keeps the checkpoint of the last finished generation
and prints the --resume command.

Every setting is a flag and may come from a TOML file (``--config FILE``, keys = flag names with
underscores); flags given on the command line override the file. Each (launch time, seed) pair
gets a directory ``t0_<t0>s/seed_<seed>/`` with:

- ``run.json``: configuration, seed, target orbit (and how its RAAN was obtained), package
  versions, the run key (hash of everything the results depend on), start and end times;
- ``generations/gen_NNNN.csv``: every generation's population (decision by name, f1, f2,
  termination reason, ``failed`` and ``failure_reason`` (gnc.objectives.FAILURE_REASONS, or
  ``invalid_decision``), payload, final altitude, maxima of the Table 8.6 quantities);
- ``checkpoint.pkl``: algorithm and population after the last finished generation (written
  atomically, so a killed run loses at most the generation in progress);
- ``front.csv``: the distinct, feasible (not failed), non-dominated individuals of the final
  generation; ``infeasible.csv``: its distinct failed individuals with their reasons (diagnosis);
  ``individuals.json`` and ``trajectory_<name>.csv`` for the individuals of thesis section 8.3.3
  (most efficient, most accurate and balanced, among the feasible front); when two of them are the
  same individual the later name is written as ``{"same_as": "<first>"}``, never twice;
- ``pareto.png``, ``convergence.png``, ``altitude_velocity.png``, ``kepler.png``.

``--algorithm moead_gen`` (default) is pygmo's generational MOEA/D, which hands each generation to
the problem's ``batch_fitness`` (the fast path on all cores); ``--algorithm moead`` is the
thesis's steady-state MOEA/D, which evaluates one individual at a time (one core). Same
decomposition and operators, but moead_gen updates the neighbourhood once per generation instead
of after each child, so the two do not give identical fronts for the same seed.

``--failure-rule strict`` (default) penalises every ascent that does not reach the target altitude
or breaks a Table 8.6 limit by more than 2 %; ``--failure-rule thesis`` is eq 5.14 as the thesis
applies it (ground, alpha range, twice a Table 8.6 limit). See gnc/objectives.py.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from .campaign.optimizer import (EXIT_INTERRUPTED, THESIS_LAUNCH_TIMES, CampaignLock, Interrupted, OptimizeError,
                                 _say, config_from_args, install_interrupt_handler, plan_text, prepare_out, run_dirs, run_one)
from .campaign.pareto import feasible


def _parse(argv):
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.optimize", description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", type=Path, help="TOML file with any of these settings (flags override it)")
    parser.add_argument("--out", type=Path, help="campaign directory")
    parser.add_argument("--resume", type=Path, help="continue the campaign in this directory (with --generations N: "
                                                    "extend it to N generations)")
    parser.add_argument("--overwrite", action="store_true", help="delete the runs an existing --out holds and start again")
    parser.add_argument("--thesis-scale", action="store_true",
                        help="allow the thesis-scale defaults (population 300, 500 generations) when neither "
                             "--population nor --generations is given")
    parser.add_argument("--population", type=int, help="population size (thesis: 300)")
    parser.add_argument("--duration", type=float, dest="duration_s",
                        help="time limit of each ascent [s] (thesis Table 5.11: 4000, the default)")
    parser.add_argument("--generations", type=int, help="number of generations (thesis: 500)")
    parser.add_argument("--seeds", type=int, nargs="+", help="seeds in [0, 2^32) (thesis: 100 200 300)")
    parser.add_argument("--algorithm", choices=("moead", "moead_gen"), help="pygmo algorithm (default moead_gen: "
                        "each generation as one batch on all cores; moead: the thesis's, one ascent at a time)")
    parser.add_argument("--lateral", action="store_true", default=None, help="optimise the lateral parameters too")
    parser.add_argument("--launch-time", type=float, nargs="+", dest="launch_times",
                        help=f"launch time(s) t0 [s] (thesis Table 8.10: {' '.join(map(str, THESIS_LAUNCH_TIMES))})")
    parser.add_argument("--bounds", help="bounds preset: table-8.7, table-8.9 (default) or table-8.13")
    parser.add_argument("--target-raan-deg", type=float, help="target RAAN [deg] in [0, 360) (default: from the "
                                                               "t0 = 0 mock run)")
    parser.add_argument("--mock-decision-vector", help="JSON decision vector of the lateral mock run that sets the "
                                                       "target RAAN (default: the centre of Table 8.13)")
    parser.add_argument("--failure-rule", choices=("strict", "thesis"),
                        help="which ascents are penalised: strict (default: not reaching the target altitude or a "
                             "Table 8.6 limit broken by > 2 %%) or thesis (eq 5.14)")
    parser.add_argument("--insertion", choices=("true", "thesis"),
                        help="insertion burn at 120 km: true (default: onto the circular orbit, horizontal, in the "
                             "plane) or thesis (along the velocity, eq 5.23 as printed: an ascent still climbing keeps "
                             "an eccentric orbit); the report gives the payload with both")
    parser.add_argument("--tables", help="directory of the vehicle tables")
    parser.add_argument("--control-law", choices=("robust", "thesis"),
                        help="G&C laws: robust (default, docs/control_robustness.md) or thesis (chapter 6 as printed)")
    parser.add_argument("--mass-preset", help="take-off and empty mass: thesis-ch8 (default: 133,800 / 58,968 kg, "
                        "thesis Tables 8.4-8.5, the masses of the chapter-8 results) or thesis-ch4 (136,079 / 59,968 kg)")
    parser.add_argument("--take-off-mass-kg", type=float, help="take-off mass [kg] (overrides the preset)")
    parser.add_argument("--empty-mass-kg", type=float, help="empty mass [kg] (overrides the preset)")
    parser.add_argument("--quiet", action="store_true", default=None, help="no progress output")
    # --- scale-out (nasp_drake/campaign/scaleout.py, docs/scaleout.md): where the runs and batches go;
    # not part of the configuration (the results do not depend on it), so --resume may change it
    parser.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786) or local:N for N local workers "
                        "(default: this process)")
    parser.add_argument("--chunk-size", type=int, help="ascents per Dask task (moead_gen; default: a worker's "
                        "kernel threads, 1 for single-core workers)")
    parser.add_argument("--concurrent-runs", type=int, help="moead_gen runs driven at once on a cluster (default 4)")
    # --- end scale-out
    return parser, parser.parse_args(argv)


def run_summary(run_dir, table) -> str:
    """The result line of a finished run (printed also under --quiet, which silences progress only)."""
    ok = feasible(table)
    line = f"{run_dir}: {len(ok)}/{len(table)} feasible (reach 120 km within the Table 8.6 limits)"
    if len(ok):
        best = ok.sort_values("payload_kg").iloc[-1]
        line += f"; most payload {best['payload_kg']:,.0f} kg (f2 {best['f2']:.4f}"
        if "node_error_deg" in best:
            line += (f", node error {best['node_error_deg']:+.2f} deg, inclination error "
                     f"{best['inclination_error_deg']:+.3f} deg")
        line += f"); best f2 {ok['f2'].min():.4f}"
    return line


def main(argv=None):
    from .campaign import problem as problem_module

    parser, args = _parse(argv)
    try:
        config, resume = config_from_args(parser, args)
        for flag, value in (("--chunk-size", args.chunk_size), ("--concurrent-runs", args.concurrent_runs)):
            if value is not None and args.scheduler is None:
                raise OptimizeError(f"{flag} applies to a Dask cluster: give --scheduler too (or drop {flag})")
        prepare_out(config, resume, args.overwrite)
        lock = CampaignLock(config.out).__enter__()
    except OptimizeError as exc:
        parser.exit(2, f"error: {exc}\n")
    try:
        # --- scale-out: the campaign's runs and batches on a Dask cluster (its flags checked first)
        if args.scheduler is not None:
            from .campaign.scaleout import main_on_cluster
            return main_on_cluster(parser, args, config, resume, before_run=lambda: _say(config, plan_text(config)))
        # --- end scale-out
        return _run_here(parser, config, resume, problem_module)
    finally:
        lock.__exit__(None, None, None)


def _run_here(parser, config, resume, problem_module) -> int:
    _say(config, plan_text(config))
    previous = install_interrupt_handler()
    try:
        for t0, seed, run_dir in run_dirs(config):
            table = run_one(config, t0, seed, run_dir, resume=resume)
            print(run_summary(run_dir, table), flush=True)
    except Interrupted as exc:
        print(str(exc), file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    except OptimizeError as exc:
        parser.exit(2, f"error: {exc}\n")
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        problem_module.INTERRUPTED = False
    return 0


if __name__ == "__main__":
    sys.exit(main())
