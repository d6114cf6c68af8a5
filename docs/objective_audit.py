"""Audit of the objectives: how many random ascents are feasible, failed and penalised (issue 16).

    python docs/objective_audit.py                      # 300 vectors of Table 8.9, seed 0
    python docs/objective_audit.py --n 50 --seed 1 --csv runs/audit.csv

Draws ``--n`` longitudinal decision vectors uniformly inside the bounds of thesis Table 8.9 (fixed
seed), flies them on the fast path (``evaluate_batch``) with the real vehicle tables and counts:

- *failed* (the truth, independent of the objective code): the run did not reach the 120 km target
  altitude, broke a Table 8.6 limit (95 kPa, 8000 kW/m^2, 1 g0) by more than 2 %, or could not
  circularise (payload <= 0);
- *penalised*: the run's objectives carry the penalty (``AscentResult.failed``);
- *feasible*: not failed;
- *rewarded failures*: failed but not penalised, the case issue 16 is about (must be 0 by default).

Runs with the code of whichever checkout it is started from, so the same command gives the
"before" and "after" numbers; it uses only attributes present in both.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

# run the checkout this script lives in, not whatever nasp_drake is installed
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

LIMITS = {"max_dynamic_pressure_pa": 95.0e3, "max_heat_flux_wm2": 8.0e6, "max_axial_acceleration_g0": 1.0}
TOLERANCE = 0.02


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=300, help="number of random vectors (default 300)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--csv", type=Path, help="write one row per run here")
    args = parser.parse_args(argv)
    from nasp_drake.campaign.problem import resolve_bounds
    from nasp_drake.simulation.scenario import AscentScenario
    from nasp_drake.simulation.evaluate import evaluate_batch
    from nasp_drake.model.vehicle.data import load_vehicle
    from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR

    names, lo, hi = resolve_bounds("table-8.9", lateral=False)
    x = lo + (hi - lo) * np.random.default_rng(args.seed).random((args.n, len(names)))
    print(f"flying {args.n} random Table 8.9 vectors (seed {args.seed}) on the fast path; "
          "the first call compiles the kernels (1-2 min)", flush=True)
    started = time.time()
    results = evaluate_batch(x, AscentScenario(), load_vehicle(Path(DEFAULT_TABLE_DIR)))
    rows = []
    for r in results:
        row = {"termination_reason": r.termination_reason, "f1": r.f1, "f2": r.f2, "payload_kg": r.payload_kg,
               "penalised": bool(r.failed), "failure_reason": getattr(r, "failure_reason", ""),
               **{k: getattr(r, k) for k in LIMITS}}
        breaks = [k for k, lim in LIMITS.items() if row[k] > (1.0 + TOLERANCE) * lim]
        row["truly_failed"] = (r.termination_reason != "target_altitude_reached") or bool(breaks) or r.payload_kg <= 0
        rows.append(row)
    df = pd.DataFrame(rows)
    if args.csv:
        df.to_csv(args.csv, index=False)
    failed, penalised = df["truly_failed"], df["penalised"]
    print(f"{len(df)} runs in {time.time() - started:.0f} s")
    print("termination reasons:", df["termination_reason"].value_counts().to_dict())
    print(f"feasible {int((~failed).sum())}, failed {int(failed.sum())}, penalised {int(penalised.sum())}, "
          f"failed but not penalised {int((failed & ~penalised).sum())}, "
          f"penalised but feasible {int((~failed & penalised).sum())}")
    print(f"negative payloads {int((df['payload_kg'] < 0).sum())}, f1 == 1 among unpenalised "
          f"{int(((df['f1'] == 1.0) & ~penalised).sum())}, best f1 of a failed run "
          f"{df.loc[failed, 'f1'].min() if failed.any() else float('nan'):.4f}, largest payload of a failed run "
          f"{df.loc[failed, 'payload_kg'].max() if failed.any() else float('nan'):.0f} kg")
    for k, lim in LIMITS.items():
        print(f"  over {k} x1.02: {int((df[k] > 1.02 * lim).sum())}, x2: {int((df[k] > 2 * lim).sum())}")
    if "failure_reason" in df and df["failure_reason"].astype(bool).any():
        print("failure reasons:", df.loc[penalised, "failure_reason"].value_counts().to_dict())
    return 0


if __name__ == "__main__":
    sys.exit(main())
