"""Refinement of an optimisation run's Pareto front (thesis section 8.3.3-8.3.4 and its recommendation).

    python -m nasp_drake.refine runs/window/t0_3600s/seed_100 --sobol 256 --local 3 --box thesis
    python -m nasp_drake.refine runs/window --sobol 128 --local 2 --box derived     # every run of a campaign

Two steps, each writing its evaluated points next to the run's generations (``refine_sobol.csv``,
``refine_local.csv``, same columns as a generation file) and merging them into the run's front
(``front.csv`` is rewritten with the distinct feasible non-dominated individuals of the run's last
generation and all refinement points; the front of the global search alone is kept as
``front_global.csv``):

1. **Sobol sample** of a refined box (scrambled, seeded: ``scipy.stats.qmc.Sobol``). ``--box thesis``:
   thesis Table 8.13 for the longitudinal parameters and, with lateral motion, Table 8.14's row of
   the run's launch time (its b is printed negative; our steepness is |b|; a launch time the table
   does not refine keeps the run's own lateral bounds). ``--box derived``: the
   thesis's rule applied to this run: for each parameter the range of the individuals of all its
   generations that reached the target altitude, widened by 10 % of that range on each side, with
   the angle-of-attack nodes extended down to -1 deg (the lowest tabulated angle).
2. **Local refinement** from ``--local K`` front members (the thesis recommends a local method
   after the global search). Each member m is improved by an epsilon-constraint compass search:
   minimise f1 subject to f2 <= f2(m) and the ascent being feasible, polling the 2n coordinate
   neighbours of the current point in one batch (both cores), moving to the best improving one,
   halving the step when none improves (initial step 5 % of the box, stop at 0.3 % or after
   ``--local-iterations`` polls). Derivative-free because the objectives are piecewise smooth
   in the nodes and jump at the termination events; a gradient method would need smoothing.
   ``--accuracy F2`` aims the refinement at the report's selection (accurate individuals, f2 <= F2,
   thesis 8.3.4): it starts from the front members that meet F2 and, where too few do, from the most
   accurate others, which first search their way down to F2 (a lexicographic penalty) and then
   minimise f1 under it. ``--node-tolerance-deg T [--inclination-tolerance-deg I]`` aims it at the
   report's selection instead: the most payload with |node error| <= T and |inclination error| <= I
   (degrees), from the feasible points of the last generation and the Sobol sample with the most
   payload within them, or the nearest to them, which first search their way in.

The run's own problem (scenario, target orbit, bounds, masses, settings) is read back from its
``checkpoint.pkl``, so the refinement flies exactly the ascents the optimiser flew.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
from pathlib import Path

from .campaign.refine import RefineError, RefineInterrupted, refine_run

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.refine", description=__doc__.split("\n\n")[0])
    parser.add_argument("path", type=Path, help="a run directory (t0_*/seed_*) or a campaign directory")
    parser.add_argument("--sobol", type=int, default=256, help="Sobol points per run (0: none; default 256)")
    parser.add_argument("--local", type=int, default=3, help="front members to refine locally (0: none; default 3)")
    parser.add_argument("--local-iterations", type=int, default=8, help="compass polls per member (default 8)")
    parser.add_argument("--box", default="thesis", choices=("thesis", "derived"),
                        help="thesis: Tables 8.13/8.14; derived: the thesis's rule on this run (default thesis)")
    parser.add_argument("--seed", type=int, default=2022, help="seed of the refinement (default 2022); each run's Sobol sample is scrambled by it together with the "
                        "run's own optimiser seed and launch time, so no two runs share a sample")
    parser.add_argument("--accuracy", type=float, default=None, metavar="F2",
                        help="start the local refinement from front members with f2 <= F2 (the report's 0.02), "
                             "or drive the most accurate ones down to it first (default: spread along the front)")
    parser.add_argument("--node-tolerance-deg", type=float, default=None,
                        help="local refinement for the report's selection: maximise payload within this |node error| "
                             "[deg] (and --inclination-tolerance-deg; default 0.1 when only this is given)")
    parser.add_argument("--inclination-tolerance-deg", type=float, default=None,
                        help="with the node tolerance: the largest |inclination error| [deg] (default 0.1)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    for name in ("sobol", "local", "local_iterations"):
        if getattr(args, name) < 0:
            parser.exit(2, f"error: --{name.replace('_', '-')} must be >= 0, got {getattr(args, name)}\n")
    if args.accuracy is not None and not (0.0 < args.accuracy < 1.0):
        parser.exit(2, f"error: --accuracy must be in (0, 1), got {args.accuracy}\n")
    if args.seed < 0:
        parser.exit(2, f"error: --seed must be >= 0, got {args.seed}\n")
    tolerances = None
    if args.node_tolerance_deg is not None or args.inclination_tolerance_deg is not None:
        if args.accuracy is not None:
            parser.exit(2, "error: give --accuracy (an f2 cap) or the tolerances, not both\n")
        tolerances = (0.25 if args.node_tolerance_deg is None else args.node_tolerance_deg,
                      0.1 if args.inclination_tolerance_deg is None else args.inclination_tolerance_deg)
        if not all(math.isfinite(v) and 0.0 < v <= 180.0 for v in tolerances):
            parser.exit(2, f"error: the tolerances must be in (0, 180] deg, got {tolerances}\n")
    path = args.path
    if not path.is_dir():
        parser.exit(2, f"error: {path}: no such directory\n")
    runs = [path] if (path / "checkpoint.pkl").exists() else sorted(p.parent for p in path.glob("t0_*s/seed_*/checkpoint.pkl"))
    if not runs:
        parser.exit(2, f"error: {path} holds no run (no checkpoint.pkl)\n")
    from .campaign import refine as refine_module

    def on_sigint(signum, frame):
        if refine_module.INTERRUPTED:  # a second Ctrl-C: stop at once
            raise KeyboardInterrupt
        refine_module.INTERRUPTED = True
        print("\nstopping after the ascents in flight (Ctrl-C again to stop at once) ...", file=sys.stderr, flush=True)

    refine_module.INTERRUPTED = False
    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        return _refine_all(runs, args, tolerances)
    except RefineInterrupted as exc:
        print(str(exc), file=sys.stderr, flush=True)
        return 130
    finally:
        signal.signal(signal.SIGINT, previous)
        refine_module.INTERRUPTED = False


def _refine_all(runs, args, tolerances) -> int:
    for run in runs:
        try:
            out = refine_run(run, args.sobol, args.local, args.local_iterations, args.box, args.seed, args.quiet,
                             args.accuracy, tolerances)
        except RefineError as exc:
            print(f"error: {exc}", file=sys.stderr)
            continue
        # the result, also under --quiet (which silences progress only)
        print(f"{run}: best payload {out['best_payload_before_kg']:.0f} -> {out['best_payload_after_kg']:.0f} kg, "
              f"front {out['front_size']} points")
    return 0


if __name__ == "__main__":
    sys.exit(main())
