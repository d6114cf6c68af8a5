"""Robustness of the G&C over the thesis search spaces (issue 12): termination-reason histograms.

    python docs/control_robustness.py --law robust|thesis [--out docs/control_robustness_<law>.csv]
                                      [--only sobol,centre,pullup,lateral,examples]

Fast path (evaluate_batch on all cores). Cases, all with the scenario defaults unless noted:

* ``sobol``    256 points of a scrambled Sobol sample (scipy.stats.qmc.Sobol, scramble=True, seed 12)
               of thesis Table 8.13's box, t0 = 0, longitudinal;
* ``centre``   the centre of Table 8.13;
* ``pullup``   examples/decision_t0_0_reaches_orbit.json with its pull-up altitude moved by -1, +1, +2 km
               (and unmoved);
* ``lateral``  128 points (Sobol seed 13) of Table 8.9 with the lateral parameters of Table 8.12
               (delta_i0, b, x_1/2) at t0 = -3600 s and at t0 = +3600 s (the same 128 vectors),
               heading guidance on, target RAAN from the thesis's mock run (as the optimiser does).

Prints one histogram of termination reasons per case, the Table 8.6 maxima (q, heat flux, axial
load) of the runs that end on energy, the payload of the runs that reach 120 km; writes one CSV
row per ascent (case, law, t0, decision vector, reason, time, payload, f1, f2, maxima).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import qmc

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from nasp_drake.gnc.decision import Decision, nominal_decision  # noqa: E402
from nasp_drake.gnc.layout import CONTROL_LAWS  # noqa: E402
from nasp_drake.gnc.settings import GncSettings  # noqa: E402
from nasp_drake.model.environment.earth import R_EARTH_MEAN as R_EARTH  # noqa: E402
from nasp_drake.outcome.objectives import TargetOrbit  # noqa: E402
from nasp_drake.campaign.problem import resolve_bounds  # noqa: E402
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.evaluate import evaluate_batch  # noqa: E402
from nasp_drake.model.vehicle.data import load_vehicle  # noqa: E402
from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR  # noqa: E402

SOBOL_SEED_8_13 = 12
SOBOL_SEED_8_9 = 13
N_8_13 = 256
N_8_9 = 128
EXAMPLE = ROOT / "examples" / "decision_t0_0_reaches_orbit.json"
ALPHA_REASONS = ("alpha_above_maximum", "alpha_below_minimum")
ENERGY_REASONS = ("target_altitude_reached", "mass_below_empty", "time_limit", "altitude_below_minimum")


def sobol_box(lower, upper, n, seed):
    sample = qmc.Sobol(d=len(lower), scramble=True, seed=seed).random(n)
    return qmc.scale(sample, lower, upper)


def run_case(name, decisions, scenario, vehicle, law):
    t_start = time.time()
    results = evaluate_batch(decisions, scenario, vehicle)
    rows = []
    for d, r in zip(decisions, results):
        pos, vel = r.final_state[0:3], r.final_state[3:6]
        radial_speed = float(np.dot(pos, vel) / np.linalg.norm(pos))  # inertial; < 0: falling back
        rows.append({"final_altitude_km": (np.linalg.norm(pos) - R_EARTH) / 1e3, "final_radial_speed_ms": radial_speed,
                     "case": name, "law": law, "t0_s": scenario.launch_time_s, **{k: v for k, v in d.to_dict().items()},
                     "reason": r.termination_reason, "time_s": r.time_s, "payload_kg": r.payload_kg, "f1": r.f1,
                     "f2": r.f2, "max_q_kpa": r.max_dynamic_pressure_pa / 1e3,
                     "max_heat_kwm2": r.max_heat_flux_wm2 / 1e3, "max_axial_g0": r.max_axial_acceleration_g0})
    df = pd.DataFrame(rows)
    report(name, df, time.time() - t_start)
    return df


def report(name, df, seconds):
    n = len(df)
    hist = Counter(df["reason"])
    n_alpha = sum(hist.get(k, 0) for k in ALPHA_REASONS)
    print(f"\n== {name}: {n} ascents, {seconds:.0f} s; alpha-limit endings {n_alpha} ({100.0 * n_alpha / n:.1f} %)")
    for reason, count in hist.most_common():
        print(f"   {reason:26s} {count:4d}")
    # an alpha ending while falling back (negative radial speed, e.g. the re-entry after an apogee below
    # 120 km at several hundred kPa) follows an energy shortfall, not a loss of control in the ascent
    alpha = df[df["reason"].isin(ALPHA_REASONS)]
    fall_back = int((alpha["final_radial_speed_ms"] < 0.0).sum())
    if n_alpha:
        print(f"   of the alpha endings: {fall_back} while falling back (re-entry after an energy shortfall), "
              f"{n_alpha - fall_back} climbing (loss of control in the ascent: {100.0 * (n_alpha - fall_back) / n:.1f} %)")
    energy = df[df["reason"].isin(ENERGY_REASONS)]
    if len(energy):
        print(f"   Table 8.6 maxima over the energy endings: q {energy.max_q_kpa.max():.1f} kPa, heat flux "
              f"{energy.max_heat_kwm2.max():.0f} kW/m^2, axial {energy.max_axial_g0.max():.3f} g0")
    orbit = df[df["reason"] == "target_altitude_reached"]
    if len(orbit):
        print(f"   reach 120 km: {len(orbit)}, payload max {orbit.payload_kg.max():.0f} kg, "
              f"median {orbit.payload_kg.median():.0f} kg")
    if n <= 8:
        for _, row in df.iterrows():
            print(f"   h_pull_up {row.pull_up_altitude_km:7.3f} km: {row.reason:24s} t {row.time_s:7.1f} s "
                  f"payload {row.payload_kg:8.1f} kg  q {row.max_q_kpa:5.1f} kPa  heat {row.max_heat_kwm2:5.0f} "
                  f"axial {row.max_axial_g0:.3f}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--law", choices=CONTROL_LAWS, default="robust", help="GncSettings.control_law")
    parser.add_argument("--out", type=Path, help="CSV of all ascents (default docs/control_robustness_<law>.csv)")
    parser.add_argument("--only", default="sobol,centre,pullup,lateral",
                        help="comma-separated cases: sobol, centre, pullup, lateral, examples")
    parser.add_argument("--examples", type=Path, nargs="*", default=[],
                        help="extra decision-vector JSON files (case 'examples', t0 = 0, longitudinal)")
    args = parser.parse_args(argv)
    cases = set(args.only.split(","))
    vehicle = load_vehicle()
    settings = dataclasses.replace(GncSettings(), control_law=args.law)
    scenario = AscentScenario(settings=settings)
    frames = []
    print(f"control law: {args.law}; Sobol seeds {SOBOL_SEED_8_13} (Table 8.13), {SOBOL_SEED_8_9} (Table 8.9)")
    if "sobol" in cases:
        names, lo, hi = resolve_bounds("table-8.13", False)
        points = sobol_box(lo, hi, N_8_13, SOBOL_SEED_8_13)
        frames.append(run_case("sobol_table_8_13", [Decision.from_vector(p) for p in points], scenario, vehicle,
                               args.law))
    if "centre" in cases:
        frames.append(run_case("centre_table_8_13", [nominal_decision()], scenario, vehicle, args.law))
    if "pullup" in cases or "examples" in cases:
        example = Decision.from_json(EXAMPLE)
    if "pullup" in cases:
        moved = [dataclasses.replace(example, pull_up_altitude_km=example.pull_up_altitude_km + dh)
                 for dh in (-1.0, 0.0, 1.0, 2.0)]
        frames.append(run_case("example_pull_up_moved", moved, scenario, vehicle, args.law))
    if "examples" in cases:
        extra = [example] + [Decision.from_json(p) for p in args.examples]
        frames.append(run_case("examples", extra, scenario, vehicle, args.law))
    if "lateral" in cases:
        from nasp_drake.campaign.optimizer import target_raan_from_mock_run

        names, lo, hi = resolve_bounds("table-8.9", True)
        points = sobol_box(lo, hi, N_8_9, SOBOL_SEED_8_9)
        decisions = [Decision.from_vector(p, lateral=True) for p in points]
        from nasp_drake.campaign.optimizer import OptimizeError

        # the target RAAN only enters f2, not how an ascent ends: the optimiser's mock run (t0 = 0, centre of
        # Table 8.13), else the example vector's (the centre does not reach orbit under the robust law), else
        # thesis Table 8.11's 306 deg
        raan, which = None, ""
        for mock in (None, EXAMPLE):
            try:
                raan = target_raan_from_mock_run(scenario, DEFAULT_TABLE_DIR, mock)
                which = "mock run of " + ("the centre of Table 8.13" if mock is None else mock.name)
                break
            except OptimizeError:
                continue
        if raan is None:
            raan, which = math.radians(306.0), "thesis Table 8.11"
        print(f"target RAAN: {math.degrees(raan):.3f} deg ({which})")
        for t0 in (-3600.0, 3600.0):
            sc = dataclasses.replace(scenario, launch_time_s=t0, target=TargetOrbit()._replace(raan=raan))
            frames.append(run_case(f"lateral_table_8_9_t0_{t0:+.0f}s", decisions, sc, vehicle, args.law))
    df = pd.concat(frames, ignore_index=True)
    out = args.out or ROOT / "docs" / f"control_robustness_{args.law}.csv"
    df.to_csv(out, index=False)
    print(f"\nwrote {out} ({len(df)} rows)")


if __name__ == "__main__":
    main()
