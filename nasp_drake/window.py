"""Launch-window campaign by continuation (thesis chapter 8): independent seeds, each a chain of launch times built
outward from t0 = 0 (global MOEA/D search seeded by the inner neighbour, Sobol sample, local search on the smooth
problem, inward pass, optionally a second outward pass and a mirror pass), then the report (Table 8.15 per seed and median,
Table 8.16, Fig 8.26, convergence).

    python -m nasp_drake.window --config results/launch_window/window.toml --out runs/window
    python -m nasp_drake.window --config results/launch_window/window.toml --out runs/window   # again: continues
    python -m nasp_drake.window --config ... --out runs/window --scheduler local:3   # one chain a Dask worker
    python -m nasp_drake.window --config ... --out runs/window --report-only          # the report again

The TOML holds the optimiser's settings (as ``python -m nasp_drake.optimize --config``: lateral, bounds,
population, generations, seeds, launch_times, masses, control law, failure rule, insertion) and a [window]
table: sobol, local_method (slsqp, cobyqa, cmaes, compass; docs/local_search.md says how they compare),
local_budget, local_starts, inward_budget, continuation, seed_population, node_tolerance_deg,
inclination_tolerance_deg, apogee_guard_km, refine_seed, outward_budget (a second outward pass),
mirror_budget (a pass from the opposite launch time's selection), select_with_guard (accurate only with the apogee
guard met). The method: nasp_drake/campaign/window.py.
Ctrl-C stops it; every finished stage is kept and the same command continues from there.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.window", description=__doc__.split("\n\n")[0],
                                     epilog="see nasp_drake/campaign/window.py for the method")
    parser.add_argument("--config", type=Path, required=True, help="window TOML (optimiser settings + [window])")
    parser.add_argument("--out", type=Path, default=None, help="campaign directory (default: out in the TOML)")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address or local:N (one seed's chain a "
                                                          "worker); default: here, one chain after another")
    parser.add_argument("--report-only", action="store_true", help="write the report of the finished stages only")
    parser.add_argument("--report", type=Path, default=None, help="report directory (default: OUT/report)")
    parser.add_argument("--overwrite", action="store_true", help="delete OUT first and start the campaign again")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)

    from .campaign import optimizer, refine
    from .campaign.window import WindowError, load_config, run_dir, run_window, summary_row, outward_order
    from .campaign.window_report import build

    try:
        config, settings = load_config(args.config, None if args.out is None else str(args.out))
    except WindowError as exc:
        print(f"python -m nasp_drake.window: {exc}", file=sys.stderr)
        return 2
    root = Path(config.out)
    if args.overwrite and not args.report_only and root.exists():
        import shutil
        if not (root / "window.toml.json").exists() and any(root.iterdir()):
            print(f"python -m nasp_drake.window: {root} is not a window campaign's directory; not deleted", file=sys.stderr)
            return 2
        shutil.rmtree(root)
    report_dir = args.report if args.report is not None else root / "report"
    wall = None
    if args.report_only:
        import pandas as pd
        rows = [summary_row(run_dir(root, t0, s), t0, s, settings) for s in config.seeds
                for t0 in outward_order(config.launch_times) if (run_dir(root, t0, s) / "run.json").exists()]
        if not rows:
            print(f"python -m nasp_drake.window: {root} holds no run of this campaign yet", file=sys.stderr)
            return 2
        seeds = pd.DataFrame(rows).sort_values(["launch_time_s", "seed"]).reset_index(drop=True)
        if (root / "window.json").exists():
            wall = json.loads((root / "window.json").read_text()).get("wall_s")
    else:
        def stop(signum, frame):
            optimizer._on_sigint(signum, frame)
            refine.INTERRUPTED = True
        signal.signal(signal.SIGINT, stop)
        try:
            seeds = run_window(config, settings, scheduler=args.scheduler, quiet=args.quiet)
        except WindowError as exc:
            print(f"python -m nasp_drake.window: {exc}", file=sys.stderr)
            return 2
        except (optimizer.Interrupted, refine.RefineInterrupted, KeyboardInterrupt) as exc:
            print(f"interrupted ({exc}); every finished stage is kept: the same command continues the campaign",
                  file=sys.stderr)
            return optimizer.EXIT_INTERRUPTED
        wall = json.loads((root / "window.json").read_text()).get("wall_s")
    build(root, report_dir, settings, seeds, wall_s=wall)
    if not args.quiet:
        print(f"report: {report_dir / 'report.md'}; per seed: {report_dir / 'seeds.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
