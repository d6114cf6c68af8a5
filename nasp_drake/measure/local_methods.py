"""The local optimisers of the smooth ascent problem (nasp_drake.campaign.local) compared on the same budget of
ascents, from the same starts: the measurement behind the default method.

    python -m nasp_drake.measure.local_methods --budget 300 --out docs/local_search.json

Cases (each: the problem of a run of the launch-window campaign of commit 2e152c0, kept in
tests/data/launch_window_2e152c0 as run.json files and the selections, and a start): a continuation start (a
neighbouring launch time's selection flown at this launch time, which misses the node by the Earth's rotation in
between) and a start from the run's own search (its selection). For each method and case: the best exact-orbit payload
within the tolerances after 25, 50, 100, ... ascents, the ascents flown, the wall time (batches on all cores;
COBYQA flies one ascent at a time), and the final node and inclination errors.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from ..campaign.local import METHODS, SmoothTarget, local_search, within
from ..campaign.refine import local_box

FIXED_CASES = Path(__file__).resolve().parents[2] / "tests" / "data" / "launch_window_2e152c0"
#: (name, launch time of the problem [s], launch time whose selection starts it [s])
CASES = (("+3600 from the +1800 selection", 3600, 1800), ("-7200 from the -3600 selection", -7200, -3600),
         ("0 from its own selection", 0, 0), ("-1800 from its own selection", -1800, -1800))


def convergence(log, target, limits, checkpoints):
    ok = within(log, target, limits)
    best = np.maximum.accumulate(np.where(ok, log["exact_orbit_payload_kg"].to_numpy(dtype=float), -np.inf))
    return {int(n): (float(best[min(n, len(best)) - 1]) if np.isfinite(best[min(n, len(best)) - 1]) else None)
            for n in checkpoints}


def main(argv=None) -> int:
    from ..campaign.refine import problem_from_record
    from ..outcome.objectives import AXIAL_LOAD_LIMIT_G0

    parser = argparse.ArgumentParser(prog="python -m nasp_drake.measure.local_methods", description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=Path, default=FIXED_CASES,
                        help="directory with run_t0_<t>s.json and selected.csv (default: the 2e152c0 campaign's)")
    parser.add_argument("--budget", type=int, default=300, help="ascents per method and case (default 300)")
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--out", type=Path, default=None, help="JSON file for the results")
    args = parser.parse_args(argv)
    checkpoints = [n for n in (25, 50, 100, 150, 200, 300, 400, 600, 800) if n <= args.budget] + [args.budget]
    out = {"budget": args.budget, "machine": platform.node(), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "cases": []}
    import pandas as pd

    selected = pd.read_csv(args.cases / "selected.csv")
    for name, t0, start_t0 in CASES:
        problem = problem_from_record(args.cases / f"run_t0_{t0}s.json")
        lower, upper = local_box(problem)
        x0 = selected.query("launch_time_s == @start_t0").iloc[0][list(problem.names)].to_numpy(dtype=float)
        s = problem.scenario.settings
        limits = (s.dynamic_pressure_limit, s.heat_flux_limit, AXIAL_LOAD_LIMIT_G0)
        target = SmoothTarget(lateral=problem.lateral)
        case = {"case": name, "launch_time_s": t0, "start_from_s": start_t0, "methods": {}}
        for method in args.methods:
            t = time.perf_counter()
            r = local_search(problem, x0, lower, upper, method=method, budget=args.budget, target=target)
            wall = time.perf_counter() - t
            log = r.log
            row = log.iloc[int(np.flatnonzero((log[list(problem.names)].to_numpy() == r.x).all(axis=1))[0])]
            case["methods"][method] = {
                "best_payload_kg": r.payload_kg if r.met else None, "flown": r.flown, "wall_s": round(wall, 1),
                "node_error_deg": float(row["node_error_deg"]), "inclination_error_deg": float(row["inclination_error_deg"]),
                "apogee_margin_km": float(row["apogee_margin_m"]) / 1e3,
                "start_payload_kg": float(log["exact_orbit_payload_kg"].iloc[0]),
                "start_met": bool(within(log.iloc[:1], target, limits)[0]),
                "convergence": convergence(log, target, limits, checkpoints)}
            c = case["methods"][method]
            print(f"{name:34s} {method:8s} best {c['best_payload_kg'] if c['best_payload_kg'] is not None else float('nan'):8.1f} kg "
                  f"after {r.flown} ascents, {wall:5.1f} s; node {c['node_error_deg']:+.3f} deg; "
                  f"by ascents flown {c['convergence']}", flush=True)
        out["cases"].append(case)
        if args.out:
            args.out.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
