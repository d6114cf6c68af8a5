"""Continuity of a launch-window campaign's selections in the decision vector: the check of
tests/test_continuity.py on any campaign's selections, every seed.

    python -m nasp_drake.measure.continuity --campaign results/launch_window --launch-time 0 3600

Along every coordinate line through a selection, seven decisions 1e-4 of the parameter's Table 8.9 range apart
are flown with the selection's run settings (its run.json). Per selection it prints whether every point reached
120 km unfailed (lines that did not are named: the selection lies within 3e-4 of the range from the edge where
the apogee stops reaching 120 km), the largest *jump* of payload, node error and apogee margin (a step of a
line's first differences away from their median; limits 1 kg, 1e-3 deg, 100 m as in the test) and the lines
whose first differences themselves exceed 1 kg (steep slope, not a discontinuity).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

STEPS = 7
LIMITS = {"payload_kg": 1.0, "node_error_deg": 1e-3, "apogee_margin_m": 100.0}


def check(decision, names, scenario, lateral, vehicle, bounds="table-8.9") -> dict:
    """The continuity measures of one selection (module docstring)."""
    from ..campaign.problem import resolve_bounds
    from ..gnc.decision import Decision
    from ..simulation.evaluate import evaluate_batch

    x0 = np.array([getattr(decision, n) for n in names], dtype=float)
    _, lo, hi = resolve_bounds(bounds, lateral)
    span = hi - lo
    points = []
    for j in range(len(names)):
        for k in range(STEPS):
            x = x0.copy()
            x[j] += (k - STEPS // 2) * 1e-4 * span[j]
            points.append(Decision.from_vector(x, lateral=lateral))
    results = evaluate_batch(points, scenario, vehicle, lateral=lateral)
    out = {"off_orbit_lines": [], "jumps": {w: (0.0, "") for w in LIMITS}, "steep_lines": {}}
    for j, name in enumerate(names):
        rs = results[j * STEPS:(j + 1) * STEPS]
        if not all(r.termination_reason == "target_altitude_reached" and not r.failed for r in rs):
            out["off_orbit_lines"].append(name)
            continue
        for what in LIMITS:
            d1 = np.diff([getattr(r, what) for r in rs])
            jump = float(np.abs(d1 - np.median(d1)).max())
            if jump > out["jumps"][what][0]:
                out["jumps"][what] = (jump, name)
            if what == "payload_kg" and np.abs(d1).max() > 1.0:
                out["steep_lines"][name] = float(np.abs(d1).max())
    out["continuous"] = not out["off_orbit_lines"] and all(out["jumps"][w][0] <= LIMITS[w] for w in LIMITS)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.measure.continuity", description=__doc__.split("\n\n")[0])
    parser.add_argument("--campaign", type=Path, default=Path("results/launch_window"),
                        help="a launch-window campaign folder (report/selected_t0_<t>s_seed_<s>.json, runs/)")
    parser.add_argument("--launch-time", type=float, nargs="+", default=[0.0, 3600.0], help="launch times [s]")
    parser.add_argument("--out", type=Path, help="also write the measures as JSON here")
    args = parser.parse_args(argv)

    from ..gnc.decision import Decision
    from ..model.vehicle.data import load_vehicle
    from ..simulation.scenario import AscentScenario

    report = args.campaign / "report"
    if not report.is_dir() or not (args.campaign / "runs").is_dir():
        parser.exit(2, f"error: --campaign {args.campaign}: not a launch-window campaign folder (needs report/ and runs/)\n")
    vehicle = load_vehicle()
    rows = []
    for t0 in args.launch_time:
        files = sorted(report.glob(f"selected_t0_{t0:g}s_seed_*.json"))
        if not files:
            parser.exit(2, f"error: --launch-time {t0:g}: no selection in {report} (selected_t0_{t0:g}s_seed_*.json)\n")
        for f in files:
            seed = int(f.stem.rsplit("_", 1)[1])
            meta = json.loads((args.campaign / "runs" / f"t0_{t0:g}s" / f"seed_{seed}" / "run.json").read_text())
            decision = Decision(**json.loads(f.read_text()))
            r = check(decision, list(meta["decision_names"]), AscentScenario.from_record(meta["scenario"]),
                      bool(meta["lateral"]), vehicle, (meta.get("config") or {}).get("bounds", "table-8.9"))
            rows.append({"launch_time_s": t0, "seed": seed, **r})
            jumps = ", ".join(f"{w} {v:.3g} ({n})" for w, (v, n) in r["jumps"].items())
            print(f"t0 = {t0:g} s, seed {seed}: {'continuous' if r['continuous'] else 'NOT continuous'}; largest "
                  f"jumps {jumps}; lines off orbit: {', '.join(r['off_orbit_lines']) or 'none'}; first differences "
                  f"> 1 kg: {', '.join(f'{n} {v:.1f} kg' for n, v in r['steep_lines'].items()) or 'none'}", flush=True)
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
