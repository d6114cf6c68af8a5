"""How random ascents of the lateral search space end: the sample behind the pull-up decision (robust law 14).

    python -m nasp_drake.measure.pullup_sample --points 1000 --seed 23 --json OUT.json [--csv OUT.csv]
                                               [--pull-up-rule speed_gate|energy]

Draws ``--points`` decision vectors uniformly in the optimiser's lateral search space (thesis Table 8.9 with the
lateral parameters of Table 8.12, ``campaign.problem.resolve_bounds("table-8.9", lateral=True)``) from a scrambled
Sobol sequence (``scipy.stats.qmc.Sobol(d=15, scramble=True, seed=SEED).random(N)``, the first N points, not a
power of two on purpose: the sample is N independent-looking points, not a balanced net), flies them with the
default scenario (robust control law, default masses, t0 = 0, strict failure rule, true insertion) through the
public batch API (``simulation.evaluate.evaluate_batch``), and reports: the count of each termination reason, how
many reach 120 km, how many end with a positive payload within the Table 8.6 limits (not failed under the strict
rule, and the maxima at or below the limits), the mean simulated seconds per ascent (overall and by reason) and the
wall time of the batch. ``--pull-up-rule`` replaces only ``GncSettings.pull_up_rule``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
import warnings

import numpy as np


def sample_points(n: int, seed: int) -> tuple[list[str], np.ndarray]:
    """(names, (n, 15) decision vectors) uniform in Table 8.9 + Table 8.12 by a scrambled Sobol sequence."""
    from scipy.stats import qmc

    from ..campaign.problem import resolve_bounds

    names, lower, upper = resolve_bounds("table-8.9", lateral=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the balance warning for n not a power of two
        unit = qmc.Sobol(d=len(lower), scramble=True, seed=seed).random(n)
    return list(names), qmc.scale(unit, lower, upper)


def summarise(results, wall_s: float) -> dict:
    """The counts and means of the module docstring for a list of AscentResult."""
    n = len(results)
    reasons: dict[str, int] = {}
    seconds: dict[str, float] = {}
    for r in results:
        reasons[r.termination_reason] = reasons.get(r.termination_reason, 0) + 1
        seconds[r.termination_reason] = seconds.get(r.termination_reason, 0.0) + r.time_s
    total = sum(r.time_s for r in results)
    within = [r for r in results if not r.failed and r.payload_kg > 0.0
              and r.max_dynamic_pressure_pa <= r.limits[0] and r.max_heat_flux_wm2 <= r.limits[1]
              and r.max_axial_acceleration_g0 <= r.limits[2]]
    positive = [r for r in results if not r.failed and r.payload_kg > 0.0]
    failed_seconds = sum(r.time_s for r in results if r.failed)
    return {
        "points": n,
        "termination_reasons": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
        "reach_120_km": reasons.get("target_altitude_reached", 0),
        "positive_payload_not_failed": len(positive),
        "positive_payload_within_table_8_6": len(within),
        "payload_max_kg": max((r.payload_kg for r in positive), default=0.0),
        "payload_median_kg": float(np.median([r.payload_kg for r in positive])) if positive else 0.0,
        "payload_sum_kg": float(sum(r.payload_kg for r in positive)),
        "mean_simulated_s": total / n if n else float("nan"),
        "mean_simulated_s_by_reason": {k: seconds[k] / reasons[k] for k in reasons},
        "share_of_simulated_s_by_reason": {k: seconds[k] / total for k in reasons} if total else {},
        "share_of_simulated_s_failed": failed_seconds / total if total else float("nan"),
        "wall_s": wall_s,
    }


def rows(names, points, results) -> list[dict]:
    """One row per ascent: the decision, how it ended and its final altitude / inertial speed."""
    from ..model.vehicle import model as M

    out = []
    for x, r in zip(points, results):
        v = np.asarray(r.final_state[M.X_VELOCITY:M.X_VELOCITY + 3])
        row = dict(zip(names, map(float, x)))
        row.update(reason=r.termination_reason, time_s=r.time_s, failed=r.failed, payload_kg=r.payload_kg,
                   final_altitude_km=r.final_altitude_m / 1e3, final_inertial_speed_ms=float(np.linalg.norm(v)),
                   apogee_margin_km=r.apogee_margin_m / 1e3, max_q_pa=r.max_dynamic_pressure_pa,
                   max_heat_wm2=r.max_heat_flux_wm2, max_axial_g0=r.max_axial_acceleration_g0)
        out.append(row)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--points", type=int, default=1000, help="number of decision vectors (default 1000)")
    parser.add_argument("--seed", type=int, default=23, help="seed of the scrambled Sobol sequence (default 23)")
    parser.add_argument("--json", default=None, help="write the summary here")
    parser.add_argument("--csv", default=None, help="write one row per ascent here")
    parser.add_argument("--pull-up-rule", default=None,
                        help="GncSettings.pull_up_rule for the sample (default: the settings' default)")
    parser.add_argument("--first", type=int, default=0, help="fly only points [first, first + points) of a "
                                                             "sample of first + points (a slice of the same sample)")
    args = parser.parse_args(argv)

    from ..gnc.decision import Decision
    from ..model.vehicle.data import load_vehicle
    from ..model.vehicle.tables import DEFAULT_TABLE_DIR
    from ..simulation.evaluate import evaluate_batch
    from ..simulation.scenario import AscentScenario

    names, points = sample_points(args.first + args.points, args.seed)
    points = points[args.first:]
    scenario = AscentScenario()
    if args.pull_up_rule is not None:
        scenario = dataclasses.replace(scenario, settings=dataclasses.replace(scenario.settings,
                                                                              pull_up_rule=args.pull_up_rule))
    vehicle = load_vehicle(DEFAULT_TABLE_DIR)
    decisions = [Decision.from_vector(p, lateral=True) for p in points]
    evaluate_batch(decisions[:2], scenario, vehicle)  # compile (or load the cache) outside the timing
    start = time.perf_counter()
    results = evaluate_batch(decisions, scenario, vehicle)
    wall = time.perf_counter() - start
    summary = summarise(results, wall)
    summary.update(seed=args.seed, first=args.first, sampler="scipy.stats.qmc.Sobol(scramble=True)",
                   bounds="table-8.9 + Table 8.12 lateral", scenario="AscentScenario() defaults",
                   pull_up_rule=scenario.settings.pull_up_rule if hasattr(scenario.settings, "pull_up_rule")
                   else "speed_gate")
    text = json.dumps(summary, indent=1)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    if args.csv:
        import pandas as pd
        pd.DataFrame(rows(names, points, results)).to_csv(args.csv, index=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
