"""The launch-window report of a campaign directory (thesis chapter 8: Tables 8.15-8.16, Fig 8.26).

    python -m nasp_drake.report runs/window              # writes runs/window/report/
    python -m nasp_drake.report runs/window --out results/launch_window --no-simulate

Reads every ``t0_<t0>s/seed_<seed>/`` run of the campaign written by ``python -m
nasp_drake.optimize`` (finished, interrupted or still running: the newest generation file stands
in for a missing front), plus any refinement points (``refine_*.csv`` beside the generations,
written by ``python -m nasp_drake.refine``). Per launch time it merges the seeds, keeps the
feasible individuals (reached the target altitude and not ``failed``), and selects the one with the most
payload whose orbit is within ``--node-tolerance-deg`` (default 0.25) of the target node and
``--inclination-tolerance-deg`` (default 0.1) of the target inclination; the thesis's own selection (section
8.3.3: the knee of the front members with f2 <= 0.02) is reported beside it. It then flies the selected
individual again on the fast path with every setting of its run (run.json: launch time, target orbit, masses,
G&C law, failure rule, insertion, duration, tables) for its trajectory, maxima and delta-V budget, unless
``--no-simulate``, and writes its decision vector with the ``simulate`` command that flies it.

Outputs in the report directory: ``report.md`` (payload table and delta-V budget table per launch
time beside the thesis's numbers, the satellite node-change comparison, provenance), ``payload.csv``,
``budget.csv``, ``raan_comparison.csv``, ``selected.csv`` and the plots ``payload_vs_launch_time.png``,
``fronts.png``, ``altitude_velocity.png``, ``raan_comparison.png``, ``budget.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .campaign.report import INCLINATION_TOLERANCE_DEG, NODE_TOLERANCE_DEG, ReportError, build_report

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.report", description=__doc__.split("\n\n")[0])
    parser.add_argument("campaign", type=Path, help="campaign directory written by python -m nasp_drake.optimize")
    parser.add_argument("--out", type=Path, help="report directory (default CAMPAIGN/report)")
    parser.add_argument("--no-simulate", action="store_true", help="do not fly the selected individuals again "
                        "(no budget, no altitude-velocity plot)")
    parser.add_argument("--node-tolerance-deg", type=float, default=NODE_TOLERANCE_DEG,
                        help=f"selection: largest |node error| [deg] (default {NODE_TOLERANCE_DEG})")
    parser.add_argument("--inclination-tolerance-deg", type=float, default=INCLINATION_TOLERANCE_DEG,
                        help=f"selection: largest |inclination error| [deg] (default {INCLINATION_TOLERANCE_DEG})")
    parser.add_argument("--tables", help="directory of the vehicle tables (default: each run's own)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    args = parser.parse_args(argv)
    try:
        build_report(args.campaign, args.out, simulate=not args.no_simulate, table_dir=args.tables, quiet=args.quiet,
                     node_tolerance_deg=args.node_tolerance_deg,
                     inclination_tolerance_deg=args.inclination_tolerance_deg)
    except ReportError as exc:
        parser.exit(2, f"error: {exc}\n")
    except OSError as exc:
        parser.exit(2, f"error: cannot write the report: {exc}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())


if __name__ == "__main__":
    sys.exit(main())
