"""Simulate one scenario and write its trajectory, summary and run record (a thin CLI over simulation.runner).

    python -m nasp_drake.simulate --scenario nominal --decision-vector examples/decision_t0_0_reaches_orbit.json --out runs/orbit
    python -m nasp_drake.simulate --scenario nominal --out runs/nominal --duration 60 --path fast
    python -m nasp_drake.simulate --scenario lateral --launch-time 3600 --delta-i0 20 --steepness 3 --x-half 0.7 --out runs/lat
    python -m nasp_drake.simulate --scenario coast --out runs/coast
    python -m nasp_drake.simulate --scenario open-loop --out runs/glide --duration 60

``nominal`` flies an ascent (default decision vector: the centre of thesis Table 8.13;
longitudinal: bank zero, launch heading for the target inclination); ``lateral`` adds the heading
guidance with the inclination deviation of eqs 5.26-5.29; ``coast`` and ``open-loop`` are plant
checks (400 km circular coast; unpowered glide from the launch state). ``--path drake`` (default)
runs the Drake Diagram, ``--path fast`` the compiled loop; both give the same ascent.
``--mass-preset`` picks the take-off and empty mass (nasp_drake.model.mission.MASS_PRESETS).

Writes ``DIR/trajectory.csv`` (columns: nasp_drake.simulation.trajectory, plus phase,
gamma_ref_deg, heading_ref_deg, alpha_cmd_deg, bank_cmd_deg for the ascents),
``DIR/summary.json`` (termination reason, final state, Kepler elements, maxima of the
constrained quantities; for ascents f1, f2, payload and the elements after the circularisation)
and ``DIR/run.json`` (scenario, decision vector, mass preset, mission, path, package versions).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from .runtime.records import atomic_write, prepare_out_dir, versions
from .model.mission import DEFAULT_MASS_PRESET, MASS_PRESETS, MISSION, mass_preset
from .simulation.runner import PATHS, PLANT_CHECKS

ASCENTS = ("nominal", "lateral")
SCENARIOS = ASCENTS + PLANT_CHECKS
STATE_NAMES = ("x_m", "y_m", "z_m", "vx_ms", "vy_ms", "vz_ms", "qw", "qx", "qy", "qz", "p_rads", "q_rads", "r_rads",
               "mass_kg")
KEPLER_NAMES = ("semi_major_axis_m", "eccentricity", "inclination_rad", "raan_rad", "arg_pericentre_rad",
                "true_anomaly_rad", "mean_anomaly_rad")
DEFAULT_DURATION_S = {"coast": 1000.0, "open-loop": 120.0}  # ascents: Table 5.11's limit (mission)
#: longest plant check [s]: a day
MAX_PLANT_CHECK_S = 86400.0


def _final(state) -> dict:
    from .model.orbit import cartesian_to_kepler_array
    from .model.vehicle import model as M

    state = np.asarray(state, dtype=float)
    kep = cartesian_to_kepler_array(np.ascontiguousarray(state[M.X_POSITION:M.X_POSITION + 3]),
                                    np.ascontiguousarray(state[M.X_VELOCITY:M.X_VELOCITY + 3]))
    return {"final_state": dict(zip(STATE_NAMES, map(float, state))),
            "kepler": dict(zip(KEPLER_NAMES, map(float, kep)))}


def ascent_summary(result) -> dict:
    """summary.json of an ascent (an AscentResult of either path)."""
    out = {"termination_reason": result.termination_reason, "time_s": float(result.time_s)}
    out.update(_final(result.final_state))
    out["maxima"] = {"dynamic_pressure_pa": result.max_dynamic_pressure_pa, "heat_flux_wm2": result.max_heat_flux_wm2,
                     "axial_acceleration_g0": result.max_axial_acceleration_g0}
    out["objectives"] = {"f1": float(result.f1), "f2": float(result.f2), "payload_kg": float(result.payload_kg),
                         "failed": bool(result.failed), "failure_reason": result.failure_reason,
                         "insertion": result.insertion,
                         "exact_orbit_payload_kg": float(result.exact_orbit_payload_kg),
                         "payload_true_insertion_kg": float(result.payload_true_insertion_kg),
                         "payload_thesis_insertion_kg": float(result.payload_thesis_insertion_kg),
                         "elements_after_circularisation": {k: float(v) for k, v in
                                                            result.kepler_after_circularisation.items()}}
    out["orbit_after_insertion"] = {"perigee_altitude_m": float(result.perigee_altitude_m),
                                    "apogee_altitude_m": float(result.apogee_altitude_m),
                                    "eccentricity": float(result.eccentricity)}
    out["accuracy"] = {"node_error_deg": float(result.node_error_deg),
                       "inclination_error_deg": float(result.inclination_error_deg),
                       "plane_error_deg": float(result.plane_error_deg)}
    out["constraint_margins"] = result.constraint_margins()
    return out


def plant_check_summary(result) -> dict:
    out = {"termination_reason": result.reason, "time_s": float(result.time_s), "steps": int(result.steps)}
    out.update(_final(result.state))
    out["maxima"] = result.maxima
    return out


def write_outputs(out_dir: Path, trajectory, summary: dict, run: dict):
    """trajectory.csv, summary.json, run.json, each written atomically."""
    tmp = out_dir / "trajectory.csv.tmp"
    trajectory.to_csv(tmp, index=False)
    os.replace(tmp, out_dir / "trajectory.csv")
    atomic_write(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    atomic_write(out_dir / "run.json", json.dumps(run, indent=2, default=float) + "\n")


def _positive(kind):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
        if not (value > 0 and math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
        return value
    return parse


def _finite(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _launch_time(text):
    value = _finite(text)
    if abs(value) > 86400.0:
        raise argparse.ArgumentTypeError(f"expected a launch time within one day, [-86400, 86400] s, got {text!r}")
    return value


def build_parser():
    from .model.vehicle.tables import TABLES_ENV

    parser = argparse.ArgumentParser(prog="python -m nasp_drake.simulate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", choices=SCENARIOS, help="which case to run (required unless --from-run)")
    parser.add_argument("--from-run", type=Path, default=None, metavar="RUN_DIR",
                        help="fly an individual of an optimisation run (a t0_*/seed_* folder) with every setting the "
                             "run used (launch time, target orbit, masses, G&C law, failure rule, insertion, "
                             "duration, tables); give the individual with --decision-vector or --individual")
    parser.add_argument("--individual", choices=("efficient", "accurate", "balanced"), default=None,
                        help="with --from-run: the run's selected individual of that name (individuals.json)")
    parser.add_argument("--out", required=True, type=Path, help="output folder (created)")
    parser.add_argument("--path", choices=PATHS, default="drake",
                        help="simulation path: the Drake Diagram (default) or the compiled fast loop (ascents)")
    parser.add_argument("--duration", type=_positive(float), default=None,
                        help=f"simulated seconds (default: {MISSION.limits.duration_max_s:g} for the ascents "
                             "(Table 5.11), 1000 coast, 120 open-loop); for the ascents it is the time limit of "
                             "Table 5.11 (reaching it ends the run with time_limit)")
    parser.add_argument("--mass-preset", choices=tuple(MASS_PRESETS), default=DEFAULT_MASS_PRESET,
                        help="take-off and empty mass: " + "; ".join(
                            f"{p.name} = {p.take_off_mass_kg:,.0f} / {p.empty_mass_kg:,.0f} kg ({p.source})"
                            for p in MASS_PRESETS.values()) + f" (default {DEFAULT_MASS_PRESET})")
    parser.add_argument("--decision-vector", type=Path, default=None,
                        help="JSON file with the decision vector by name (ascents; default: centre of Table 8.13)")
    parser.add_argument("--delta-i0", type=_finite, default=None, help="lateral: initial inclination deviation [deg]")
    parser.add_argument("--steepness", type=_finite, default=None, help="lateral: steepness b of eq 5.26 [-]")
    parser.add_argument("--x-half", type=_finite, default=None, help="lateral: x_1/2 of eq 5.28, in (0, 1)")
    parser.add_argument("--control-law", choices=("robust", "thesis"), default=None,
                        help="G&C laws: robust (default, docs/control_robustness.md) or thesis (chapter 6 as printed)")
    parser.add_argument("--failure-rule", choices=("strict", "thesis"), default=None,
                        help="which ascents are failed: strict (default: not at 120 km or a Table 8.6 limit broken by "
                             "> 2 %%) or thesis (eq 5.14)")
    parser.add_argument("--insertion", choices=("true", "thesis"), default=None,
                        help="insertion burn at 120 km: true (default: onto the circular orbit) or thesis (along the "
                             "velocity, eq 5.23 as printed)")
    parser.add_argument("--target-raan-deg", type=_finite, default=None,
                        help="target RAAN [deg] in [0, 360) that f2 and the node error are measured against "
                             "(default: thesis Table 8.11, 306 deg)")
    parser.add_argument("--dt", type=_positive(float), default=0.1, help="RK4 step [s] (default 0.1)")
    parser.add_argument("--launch-time", type=_launch_time, default=0.0, help="launch time t0 [s] (Earth orientation)")
    parser.add_argument("--log-every", type=_positive(int), default=10, help="log one row every N steps")
    parser.add_argument("--tables", type=Path, default=None,
                        help=f"folder of the vehicle tables (default: ${TABLES_ENV}, else the repository's tables/, "
                             "else the copy installed with the package)")
    parser.add_argument("--overwrite", action="store_true", help="replace the results an --out folder already holds")
    parser.add_argument("--quiet", action="store_true", help="no progress bar (the result line is printed)")
    return parser


def _check_out(out: Path, overwrite: bool):
    """Refuse an --out that is a file, or that holds results of an earlier run (unless --overwrite)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a folder; give a folder path")
    if out.is_dir() and not overwrite and any((out / name).exists() for name in ("summary.json", "trajectory.csv")):
        raise ValueError(f"--out {out} already holds results (summary.json); give a new folder or --overwrite")


def read_decision_file(path: Path):
    """The Decision in JSON file ``path``; a ValueError naming the problem if it is not an object of numbers."""
    from .gnc.decision import Decision

    try:
        data = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"cannot read decision vector file {path}: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a decision vector file holds one JSON object of parameter: number pairs "
                         f"(see examples/), got {type(data).__name__}")
    for name, value in data.items():
        wanted = bool if name == "lateral" else (int, float)
        if not isinstance(value, wanted) or (name != "lateral" and isinstance(value, bool)):
            kind = "true or false" if name == "lateral" else "a number"
            raise ValueError(f"{path}: decision parameter {name} must be {kind}, got {json.dumps(value)}")
    return Decision.from_json(path)


def _decision(args):
    from .gnc.decision import nominal_decision

    base = read_decision_file(args.decision_vector) if args.decision_vector else nominal_decision()
    lateral = {"lateral": args.scenario == "lateral"}
    for key, value in (("delta_i0_deg", args.delta_i0), ("steepness", args.steepness), ("x_half", args.x_half)):
        if value is not None:
            lateral[key] = value
    return dataclasses.replace(base, **lateral)


#: the flags a run's record sets: refused beside --from-run (the run's own settings are flown)
_RUN_SETTINGS = ("scenario", "duration", "mass_preset", "delta_i0", "steepness", "x_half", "launch_time", "tables",
                 "control_law", "failure_rule", "insertion", "target_raan_deg")


def _from_run(args, argv):
    """(scenario, decision, vehicle tables, record) of ``--from-run``."""
    from .campaign.runs import RunRecordError, decision_of, read_run, run_tables

    flags = {f"--{k.replace('_', '-')}" for k in _RUN_SETTINGS} | {"--dt"}
    given = sorted({a.split("=")[0] for a in argv if a.split("=")[0] in flags})
    if given:
        raise ValueError(f"--from-run flies the run's own settings; {', '.join(given)} cannot change them (drop "
                         "them, or fly the decision vector without --from-run)")
    if (args.decision_vector is None) == (args.individual is None):
        raise ValueError("--from-run needs the individual: --decision-vector FILE or --individual NAME (one of them)")
    record = read_run(args.from_run)
    if args.individual is not None:
        path = Path(args.from_run) / "individuals.json"
        try:
            chosen = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise RunRecordError(f"{path}: unreadable ({exc})") from None
        entry = chosen.get(args.individual)
        while isinstance(entry, dict) and "same_as" in entry:
            entry = chosen.get(entry["same_as"])
        if not isinstance(entry, dict) or "decision" not in entry:
            raise RunRecordError(f"{path} has no individual {args.individual!r} (the run found no feasible front?)")
        decision = decision_of(record, entry["decision"])
    else:
        decision = read_decision_file(args.decision_vector)
        if decision.lateral != record.lateral:
            decision = dataclasses.replace(decision, lateral=record.lateral)
    return record.scenario, decision, run_tables(record), record


def _ascent_settings(args) -> dict:
    """The AscentScenario fields the ascent flags set (control law, failure rule, insertion, target RAAN)."""
    from .gnc.settings import GncSettings
    from .outcome.objectives import TargetOrbit

    out = {}
    if args.control_law is not None or args.dt != 0.1:  # the G&C update period is the RK4 step
        out["settings"] = GncSettings(control_law=args.control_law or "robust", update_period=args.dt)
    if args.failure_rule is not None:
        out["failure_rule"] = args.failure_rule
    if args.insertion is not None:
        out["insertion"] = args.insertion
    if args.target_raan_deg is not None:
        if not 0.0 <= args.target_raan_deg < 360.0:
            raise ValueError(f"--target-raan-deg must be in [0, 360), got {args.target_raan_deg:g}")
        out["target"] = TargetOrbit()._replace(raan=math.radians(args.target_raan_deg))
    return out


def run(args, argv) -> tuple:
    """Run what ``args`` asks; returns (trajectory DataFrame, summary, run record)."""
    from .simulation import runner

    started = time.time()
    masses = mass_preset(args.mass_preset)
    from_run = None
    if args.from_run is not None:
        scenario, decision, tables, from_run = _from_run(args, argv)
        args.tables, args.scenario = Path(tables), ("lateral" if from_run.lateral else "nominal")
        duration = scenario.duration_s
    elif args.scenario is None:
        raise ValueError("--scenario is required (or --from-run RUN_DIR)")
    elif args.individual is not None:
        raise ValueError("--individual picks an individual of a run: give --from-run RUN_DIR")
    else:
        duration = args.duration or DEFAULT_DURATION_S.get(args.scenario, MISSION.limits.duration_max_s)
        longest = MISSION.limits.duration_max_s if args.scenario in ASCENTS else MAX_PLANT_CHECK_S
        if duration > longest:
            raise ValueError(f"--duration must be at most {longest:g} s for the {args.scenario} scenario "
                             + ("(the time limit of thesis Table 5.11)" if args.scenario in ASCENTS else
                                "(a day of coasting)") + f", got {duration:g}")
    n_steps = int(round(duration / args.dt))
    if from_run is not None:
        pass
    elif args.scenario in ASCENTS:
        if args.scenario == "nominal" and any(v is not None for v in (args.delta_i0, args.steepness, args.x_half)):
            raise ValueError("--delta-i0, --steepness and --x-half are the lateral guidance's parameters: give "
                             "--scenario lateral (the nominal ascent holds its launch heading)")
        decision = _decision(args)
        scenario = runner.scenario_with_masses(args.mass_preset, launch_time_s=args.launch_time, duration_s=duration,
                                               dt_s=args.dt, **_ascent_settings(args))
    else:
        for flag in ("control_law", "failure_rule", "insertion", "target_raan_deg"):
            if getattr(args, flag) is not None:
                raise ValueError(f"--{flag.replace('_', '-')} applies to the nominal and lateral ascents only")
        if args.decision_vector or args.delta_i0 is not None or args.steepness is not None or args.x_half is not None:
            raise ValueError("--decision-vector, --delta-i0, --steepness and --x-half apply to the nominal and "
                             "lateral scenarios only")
        if args.path != "drake":
            raise ValueError(f"the {args.scenario} plant check runs on the Drake path only; drop --path fast")
        decision = None
        scenario = runner.PlantCheck(args.scenario, duration_s=duration, dt_s=args.dt, launch_time_s=args.launch_time,
                                     take_off_mass_kg=masses.take_off_mass_kg, empty_mass_kg=masses.empty_mass_kg)
    vehicle = runner.load_tables(args.tables)
    bar, progress = None, None
    if not args.quiet and args.path == "drake":
        from tqdm import tqdm
        bar = tqdm(total=n_steps, unit="step", desc=args.scenario)
        progress = lambda done, total: bar.update(1)  # noqa: E731
    try:
        if decision is not None:
            result = runner.simulate(scenario, decision, path=args.path, vehicle=vehicle, trajectory=True,
                                     log_every=args.log_every, progress=progress)
            trajectory, summary = result.trajectory, ascent_summary(result)
        else:
            result = runner.simulate_plant_check(scenario, vehicle=vehicle, log_every=args.log_every,
                                                 progress=progress)
            trajectory, summary = result.log, plant_check_summary(result)
    finally:
        if bar is not None:
            bar.total = bar.n  # the run ended (termination, Table 5.11) before the time limit: the bar ends with it
            bar.refresh()
            bar.close()
    from .model.vehicle.tables import default_table_dir
    record = {"scenario_name": args.scenario, "path": args.path, "scenario": runner.scenario_record(scenario),
              "from_run": (None if from_run is None else {"run_dir": str(from_run.run_dir), "source": from_run.source}),
              "decision": decision.to_dict() if decision is not None else None,
              "mass_preset": dataclasses.asdict(masses), "mission": MISSION.to_dict(),
              "tables": str(args.tables or default_table_dir()), "versions": versions(), "argv": list(argv),
              "started_unix": started, "wall_time_s": time.time() - started}
    return trajectory, summary, record


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        _check_out(args.out, args.overwrite)  # before the flight: a refusal costs nothing
        trajectory, summary, record = run(args, argv)
        out = prepare_out_dir(args.out)
        write_outputs(out, trajectory, summary, record)
    except (ValueError, TypeError, KeyError) as exc:  # TableError is a ValueError
        parser.exit(2, f"error: {exc}\n")
    # the result, also under --quiet (which silences progress only)
    objectives = summary.get("objectives")
    if objectives is None:
        print(f"{summary['termination_reason']} at t = {summary['time_s']:.1f} s; "
              f"wrote {out}/trajectory.csv, summary.json, run.json")
    else:
        verdict = (f"FAILED ({objectives['failure_reason']})" if objectives["failed"] else
                   f"orbit: payload {objectives['payload_kg']:,.0f} kg ({objectives['insertion']} insertion), "
                   f"{objectives['exact_orbit_payload_kg']:,.0f} kg to the exact target orbit, node error "
                   f"{summary['accuracy']['node_error_deg']:+.3f} deg, inclination error "
                   f"{summary['accuracy']['inclination_error_deg']:+.3f} deg, perigee "
                   f"{summary['orbit_after_insertion']['perigee_altitude_m'] / 1e3:.1f} km")
        print(f"{summary['termination_reason']} at t = {summary['time_s']:.1f} s: {verdict}; f1 {objectives['f1']:.4f}, "
              f"f2 {objectives['f2']:.4f}; wrote {out}/trajectory.csv, summary.json, run.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
