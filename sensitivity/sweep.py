"""Sensitivity sweeps of the ascent: one parameter at a time, or Monte-Carlo dispersions.

    python -m sensitivity.sweep --param elevon_bias --out runs/elevon
    python -m sensitivity.sweep --param initial_speed --levels -10 -5 5 10 --decision-vector dv.json --out runs/speed
    python -m sensitivity.sweep --from-run runs/opt/t0_0s/seed_100 --individual balanced --param pull_up_altitude --out runs/pu
    python -m sensitivity.sweep --monte-carlo 200 --dist elevon_bias=normal:0,0.1 --dist initial_speed=uniform:-5,5 \
        --seed 1 --sobol --out runs/mc
    python -m sensitivity.sweep ... --scheduler tcp://host:8786      # run on a Dask cluster

Writes ``DIR/results.jsonl`` as runs finish (a crashed worker loses only its run), then
``DIR/sweep.csv`` (one row per run: parameter, level, termination reason, reached target, failed
and failure reason (gnc.objectives), final altitude, payload, f1, f2, maxima of dynamic pressure,
heat flux and axial acceleration, node and inclination errors, apogee margin, payload to the exact
target orbit, duration, and ``case_hash``), ``DIR/run.json`` and plots: altitude against
time per level (cf. thesis Figs 9.17-9.29) and the outputs against the level; for Monte Carlo the
success rate (runs that did not fail) with its 95 % Wilson interval, the payload distribution,
scatter plots and (``--sobol``) first-order and total Sobol indices of the payload (Saltelli
sampling, Jansen estimator).

Reuse: every stored result carries the hash of its full case (decision vector, launch time,
perturbations and levels, failure rule, package version, fingerprints of the code and the tables;
nasp_drake.runtime.records). Running a command again reuses exactly the results whose hash matches and
flies the rest; results of other cases in the folder (another vector, another --param) are never
reused nor reported. Ctrl-C or a kill stops the worker processes with the sweep.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import signal
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from . import catalogue

_VEHICLES = {}


def _vehicle(table_dir):
    if table_dir not in _VEHICLES:
        from nasp_drake.model.vehicle.data import load_vehicle
        _VEHICLES[table_dir] = load_vehicle(Path(table_dir))
    return _VEHICLES[table_dir]


def case_key(case: dict) -> str:
    """Hash of everything a case's result depends on (the index, a position in one sweep, is not part of it)."""
    from nasp_drake.runtime.records import case_hash, code_fingerprint, tables_fingerprint, versions
    content = {k: v for k, v in case.items() if k not in ("index", "tables")}
    return case_hash(content, versions().get("nasp_drake"), code_fingerprint(), tables_fingerprint(case["tables"]))


def run_case(case: dict) -> dict:
    """One perturbed ascent on the fast path (picklable: runs in worker processes or on Dask)."""
    from nasp_drake.gnc.decision import Decision
    from nasp_drake.simulation.scenario import AscentScenario
    from nasp_drake.simulation.evaluate import evaluate

    decision = Decision(**case["decision"])
    if "scenario" in case:  # the whole scenario (a run's own settings with --from-run)
        scenario = AscentScenario.from_record(case["scenario"])
    else:
        scenario = AscentScenario(launch_time_s=case["launch_time_s"], failure_rule=case.get("failure_rule", "strict"),
                                  duration_s=float(case.get("duration_s", 4000.0)))
    scenario, decision = catalogue.apply_all(scenario, decision, case["levels"])
    with_trajectory = bool(case.get("trajectory", True))
    result = evaluate(decision, scenario, _vehicle(case["tables"]), trajectory=with_trajectory,
                      log_every=case.get("log_every", 20))
    traj = result.trajectory
    curves = ({"t_s": traj["t_s"].tolist(), "altitude_m": traj["altitude_m"].tolist(),
               "flight_path_angle_deg": traj["flight_path_angle_deg"].tolist()} if with_trajectory else {})
    return {
        "index": case["index"], "case_hash": case.get("case_hash") or case_key(case),
        **{f"level_{k}": v for k, v in case["levels"].items()},
        "termination_reason": result.termination_reason,
        "reached_target": result.termination_reason == "target_altitude_reached",
        "failed": bool(result.failed), "failure_reason": result.failure_reason,
        "final_altitude_m": result.final_altitude_m, "payload_kg": result.payload_kg,
        "f1": result.f1, "f2": result.f2, "max_dynamic_pressure_pa": result.max_dynamic_pressure_pa,
        "max_heat_flux_wm2": result.max_heat_flux_wm2, "max_axial_acceleration_g0": result.max_axial_acceleration_g0,
        "node_error_deg": result.node_error_deg, "inclination_error_deg": result.inclination_error_deg,
        "apogee_margin_m": result.apogee_margin_m, "exact_orbit_payload_kg": result.exact_orbit_payload_kg,
        "time_s": result.time_s, **curves,
    }


#: the per-run time histories of run_case (kept in results.jsonl, left out of the tables)
CURVES = ("t_s", "altitude_m", "flight_path_angle_deg")


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def parse_distribution(text: str):
    """``name=normal:mu,sigma`` or ``name=uniform:low,high`` -> (name, kind, a, b)."""
    try:
        name, spec = text.split("=", 1)
        kind, args = spec.split(":", 1)
        a, b = (float(v) for v in args.split(","))
    except ValueError:
        raise ValueError(f"cannot read distribution {text!r}; expected name=normal:mu,sigma or name=uniform:low,high")
    catalogue.get(name)
    if kind not in ("normal", "uniform"):
        raise ValueError(f"distribution {text!r}: kind must be normal or uniform")
    if (kind == "normal" and not b >= 0) or (kind == "uniform" and not a <= b):
        raise ValueError(f"distribution {text!r}: needs sigma >= 0 (normal) or low <= high (uniform)")
    return name, kind, a, b


def sample(dists, u):
    """Map uniform [0, 1) samples u (N x d) through the distributions."""
    from scipy.stats import norm
    out = np.empty_like(u)
    for j, (_, kind, a, b) in enumerate(dists):
        out[:, j] = a + b * norm.ppf(np.clip(u[:, j], 1e-12, 1 - 1e-12)) if kind == "normal" else a + (b - a) * u[:, j]
    return out


def wilson_interval(successes: int, n: int, z=1.959963984540054):
    if n == 0:
        return (float("nan"), float("nan"))
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def sobol_indices(f_a, f_b, f_ab):
    """First-order (Saltelli 2010) and total (Jansen 1999) indices from f(A), f(B), f(AB_i) (N, N, d x N).

    f(B) is centred on the sample mean in the first-order estimator (same expectation, much lower
    variance when the output's mean is large against its spread, as a payload is).
    """
    both = np.concatenate([f_a, f_b])
    var = np.var(both, ddof=1)
    if var == 0:
        return np.zeros(len(f_ab)), np.zeros(len(f_ab))
    centred = f_b - both.mean()
    first = np.array([np.mean(centred * (fi - f_a)) / var for fi in f_ab])
    total = np.array([0.5 * np.mean((f_a - fi) ** 2) / var for fi in f_ab])
    return first, total


def _load_done(path: Path) -> dict:
    """Stored results by case hash (rows without one, from older versions, are never reused)."""
    done = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
                done[row["case_hash"]] = row
            except (json.JSONDecodeError, KeyError, TypeError):
                continue  # a line cut by a crash, or a row of an older version
    return done


def run_cases(cases, out: Path, executor, quiet=False):
    """Run the cases whose full-case hash is not in results.jsonl yet; append each result as it arrives.

    A stored row is reused only for the case with the same hash (same decision vector, launch time,
    perturbations and levels, settings, code and tables); it gets the index of the case it now answers.
    """
    from tqdm import tqdm
    for c in cases:
        c.setdefault("case_hash", case_key(c))
    log = out / "results.jsonl"
    done = _load_done(log)
    todo = [c for c in cases if c["case_hash"] not in done]
    if not quiet:
        wanted = {c["case_hash"] for c in cases}
        stale = sum(1 for h in done if h not in wanted)
        print(f"sweep: {len(cases)} run(s) into {out}: {len(cases) - len(todo)} reused (same case hash), "
              f"{len(todo)} to fly" + (f", {stale} stored result(s) of other cases ignored" if stale else "")
              + " (the first ascent of each worker compiles the kernels, 1-2 min)", file=sys.stderr, flush=True)
    errors = {}
    with open(log, "a") as fh, tqdm(total=len(cases), initial=len(cases) - len(todo), disable=quiet, unit="run") as bar:
        for i, result in executor.map_unordered(run_case, todo):
            if isinstance(result, Exception):
                errors[todo[i]["index"]] = repr(result)
            else:
                fh.write(json.dumps(result) + "\n")
                fh.flush()
                done[result["case_hash"]] = result
            bar.update(1)
    rows = []
    for c in cases:
        if c["case_hash"] in done:
            rows.append({**done[c["case_hash"]], "index": c["index"]})
    return rows, errors


#: axis labels of the sweep outputs (name [unit])
OUTPUT_LABELS = {"payload_kg": "payload [kg]", "f1": "f1, normalised propellant [-]", "f2": "f2, target orbit [-]",
                 "max_dynamic_pressure_pa": "max dynamic pressure [Pa]", "max_heat_flux_wm2": "max heat flux [W/m^2]",
                 "max_axial_acceleration_g0": "max axial acceleration [g0]", "final_altitude_m": "final altitude [m]"}


def _plots(out, table, rows, parameter=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 5))
    for row in rows:
        label = ", ".join(f"{k[6:]}={v:g}" for k, v in row.items() if k.startswith("level_")) if parameter else None
        ax.plot(np.array(row["t_s"]), np.array(row["altitude_m"]) / 1e3, lw=1, label=label)
    ax.set(xlabel="time [s]", ylabel="altitude [km]", title="altitude against time (cf. thesis Figs 9.17-9.29)")
    if parameter and len(rows) <= 12:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "altitude_time.png", dpi=120)
    plt.close(fig)
    if parameter:
        col = f"level_{parameter}"
        p = catalogue.get(parameter)
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
        t = table.sort_values(col)
        failed = t["failed"].astype(bool).to_numpy() if "failed" in t else np.zeros(len(t), bool)
        # the final altitude is the 120 km termination for every run that reaches orbit (its 1-13 m
        # overshoot is one RK4 step, meaningless): the limits that matter are shown instead
        for ax, y in zip(axes, ("payload_kg", "f2", "max_dynamic_pressure_pa")):
            ax.plot(t[col], t[y], "-", c="0.6", lw=1)
            ax.scatter(t.loc[~failed, col], t.loc[~failed, y], c="tab:blue", s=16, label="reaches orbit")
            ax.scatter(t.loc[failed, col], t.loc[failed, y], c="tab:red", marker="x", s=20, label="failed")
            ax.set(xlabel=f"{parameter.replace('_', ' ')} [{p.unit}]", ylabel=OUTPUT_LABELS[y])
        axes[2].axhline(95e3, c="k", ls="--", lw=1, label="Table 8.6 limit")
        axes[0].legend(fontsize=7)
        axes[2].legend(fontsize=7)
        fig.suptitle(f"outputs against the {p.enters}")
        fig.tight_layout()
        fig.savefig(out / "outputs_vs_level.png", dpi=120)
        plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sensitivity.sweep", description=__doc__.split("\n\n")[0])
    parser.add_argument("--param", help=f"perturbation to sweep one at a time: {', '.join(catalogue.CATALOGUE)}")
    parser.add_argument("--levels", type=float, nargs="+", help="levels in the perturbation's unit (default: its own)")
    parser.add_argument("--decision-vector", type=Path, help="JSON decision vector by name (default: Table 8.13 centre)")
    parser.add_argument("--from-run", type=Path, help="an optimisation run directory (t0_*/seed_*): fly its selected "
                        "--individual with every setting of the run (masses, G&C law, target node, insertion, tables)")
    parser.add_argument("--individual", choices=("efficient", "accurate", "balanced"), default="balanced",
                        help="with --from-run: the run's selected individual of that name (default balanced)")
    parser.add_argument("--launch-time", type=float, default=None, help="launch time t0 [s] (default 0 or the run's)")
    parser.add_argument("--monte-carlo", type=int, help="number of joint dispersions")
    parser.add_argument("--dist", action="append", default=[], help="name=normal:mu,sigma or name=uniform:low,high")
    parser.add_argument("--dist-file", type=Path, help="TOML file: [dist] name = 'normal:mu,sigma'")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the dispersions")
    parser.add_argument("--sobol", action="store_true", help="Saltelli sampling and Sobol indices (N (d + 2) runs)")
    parser.add_argument("--scheduler", help="Dask scheduler address (default: local processes)")
    parser.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    parser.add_argument("--tables", default=None, help="directory of the vehicle tables")
    parser.add_argument("--failure-rule", choices=("strict", "thesis"), default="strict",
                        help="which runs count as failed (gnc.objectives): strict (default) or thesis (eq 5.14)")
    parser.add_argument("--duration", type=float, default=4000.0,
                        help="time limit of each ascent [s] (thesis Table 5.11: 4000, the default)")
    parser.add_argument("--mass-preset", choices=("thesis-ch8", "thesis-ch4"), default=None,
                        help="take-off and empty mass: thesis-ch8 (default of every command: 133,800 / 58,968 kg) or "
                             "thesis-ch4 (136,079 / 59,968 kg)")
    parser.add_argument("--control-law", choices=("robust", "thesis"), default=None,
                        help="G&C laws: robust (default, docs/control_robustness.md) or thesis (chapter 6 as printed)")
    parser.add_argument("--insertion", choices=("true", "thesis"), default=None,
                        help="insertion burn at 120 km: true (default: onto the circular orbit) or thesis (eq 5.23)")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bar (the results are printed)")
    args = parser.parse_args(argv)

    from nasp_drake.gnc.decision import Decision, nominal_decision
    from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR
    from nasp_drake.runtime.executor import make_executor

    try:
        if (args.param is None) == (args.monte_carlo is None):
            raise ValueError("give exactly one of --param NAME (one at a time) or --monte-carlo N")
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers must be at least 1, got {args.workers}")
        if args.scheduler is not None:
            from nasp_drake.runtime.executor import check_scheduler
            check_scheduler(args.scheduler)
        if not (math.isfinite(args.duration) and 0.0 < args.duration <= 4000.0):
            raise ValueError(f"--duration must be in (0, 4000] s (thesis Table 5.11), got {args.duration}")
        if not 0 <= args.seed < 2 ** 63:
            raise ValueError(f"--seed must lie in [0, 2^63), got {args.seed}")
        if args.levels and not all(math.isfinite(v) for v in args.levels):
            raise ValueError(f"--levels must be finite numbers, got {args.levels}")
        if args.launch_time is not None and not (math.isfinite(args.launch_time) and abs(args.launch_time) <= 86400.0):
            raise ValueError(f"--launch-time must be finite and within +-86400 s (thesis Table 8.10: +-7200 s), "
                             f"got {args.launch_time}")
        if args.out.exists() and not args.out.is_dir():
            raise ValueError(f"--out {args.out} is a file, not a folder")
        if args.tables is not None and not Path(args.tables).is_dir():
            raise ValueError(f"--tables {args.tables}: no such folder (it holds the vehicle tables)")
        launch_time = args.launch_time
        if args.from_run:
            if not (args.from_run / "individuals.json").is_file() or not (args.from_run / "run.json").is_file():
                raise ValueError(f"--from-run {args.from_run}: not a finished optimisation run (needs individuals.json "
                                 "and run.json, in a t0_*/seed_* folder of an optimize --out)")
            try:
                individuals = json.loads((args.from_run / "individuals.json").read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise ValueError(f"--from-run {args.from_run}: cannot read it: {exc}") from None
            entry = individuals.get(args.individual)
            if isinstance(entry, dict) and "same_as" in entry:  # the selection named one individual twice
                entry = individuals.get(entry["same_as"])
            if not isinstance(entry, dict) or "decision" not in entry:
                raise ValueError(f"{args.from_run} has no {args.individual!r} individual; it has "
                                 f"{sorted(k for k, v in individuals.items() if 'decision' in v)}")
            decision = Decision(**entry["decision"])
            from nasp_drake.campaign.runs import read_run, run_tables
            record = read_run(args.from_run)  # the run's own settings: masses, G&C law, target node, insertion, ...
            for flag, given in (("--failure-rule", args.failure_rule != "strict"), ("--duration", args.duration != 4000.0),
                                ("--mass-preset", args.mass_preset is not None),
                                ("--control-law", args.control_law is not None),
                                ("--insertion", args.insertion is not None)):
                if given:
                    raise ValueError(f"--from-run flies the run's own settings; {flag} cannot change them")
            run_scenario = record.scenario
            launch_time = record.launch_time_s if launch_time is None else launch_time
            if args.tables is None:
                args.tables = run_tables(record)
        elif args.decision_vector:
            decision = Decision.from_json(args.decision_vector)
        else:
            decision = nominal_decision()
        launch_time = 0.0 if launch_time is None else launch_time
        tables = str(args.tables or DEFAULT_TABLE_DIR)
        from nasp_drake.simulation.scenario import AscentScenario
        if args.from_run:
            scenario = dataclasses.replace(run_scenario, launch_time_s=float(launch_time))
        else:
            from nasp_drake.gnc.settings import GncSettings
            from nasp_drake.model.mission import DEFAULT_MASS_PRESET, mass_preset
            masses = mass_preset(args.mass_preset or DEFAULT_MASS_PRESET)
            scenario = AscentScenario(launch_time_s=float(launch_time), failure_rule=args.failure_rule,
                                      duration_s=float(args.duration), take_off_mass_kg=masses.take_off_mass_kg,
                                      empty_mass_kg=masses.empty_mass_kg, insertion=args.insertion or "true",
                                      settings=GncSettings(control_law=args.control_law or "robust"))
        base = {"decision": dataclasses.asdict(decision), "launch_time_s": launch_time, "tables": tables,
                "failure_rule": scenario.failure_rule, "duration_s": scenario.duration_s,
                "scenario": scenario.to_record()}
        dists = []
        if args.param:
            p = catalogue.get(args.param)
            levels = list(args.levels if args.levels else p.default_levels)
            if 0.0 not in levels:
                levels = [0.0] + levels  # the unperturbed reference
            for v in levels:
                p.check(float(v))
            cases = [{**base, "index": i, "levels": {args.param: float(v)}} for i, v in enumerate(levels)]
        else:
            specs = list(args.dist)
            if args.dist_file:
                try:
                    specs += [f"{k}={v}" for k, v in tomllib.loads(args.dist_file.read_text()).get("dist", {}).items()]
                except (OSError, tomllib.TOMLDecodeError) as exc:
                    raise ValueError(f"cannot read distribution file {args.dist_file}: {exc}")
            dists = [parse_distribution(s) for s in specs]
            if not dists:
                raise ValueError("--monte-carlo needs at least one --dist or a --dist-file")
            if args.monte_carlo < 2:
                raise ValueError("--monte-carlo N needs N >= 2")
            rng = np.random.default_rng(args.seed)
            d = len(dists)
            if args.sobol:
                a, b = sample(dists, rng.random((args.monte_carlo, d))), sample(dists, rng.random((args.monte_carlo, d)))
                blocks = [a, b] + [np.where(np.arange(d) == j, b, a) for j in range(d)]
                samples = np.vstack(blocks)
            else:
                samples = sample(dists, rng.random((args.monte_carlo, d)))
            cases = [{**base, "index": i, "levels": {dists[j][0]: float(s[j]) for j in range(d)}}
                     for i, s in enumerate(samples)]
            for j, (name, *_rest) in enumerate(dists):
                lo, hi = float(samples[:, j].min()), float(samples[:, j].max())
                try:
                    catalogue.get(name).check(lo)
                    catalogue.get(name).check(hi)
                except ValueError as exc:
                    raise ValueError(f"the --dist of {name} draws levels in [{lo:g}, {hi:g}]: {exc}") from None
    except ValueError as exc:
        parser.exit(2, f"error: {exc}\n")

    out = args.out
    try:
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "results.jsonl", "a"):
            pass
    except OSError as exc:
        parser.exit(2, f"error: --out {out} cannot be written: {exc.strerror or exc}\n")
    started = time.time()
    # a kill (SIGTERM) unwinds like Ctrl-C, so the executor stops its worker processes
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        try:
            executor = make_executor(args.scheduler, args.workers)
        except (ValueError, OSError, TimeoutError) as exc:
            parser.exit(2, f"error: --scheduler {args.scheduler}: cannot start or reach it: {exc}\n")
        rows, errors = run_cases(cases, out, executor, quiet=args.quiet)
    except KeyboardInterrupt:
        print(f"interrupted: the finished runs are kept in {out / 'results.jsonl'}; the same command flies the rest",
              file=sys.stderr, flush=True)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    table = pd.DataFrame([{k: v for k, v in r.items() if k not in CURVES} for r in rows])
    if table.empty:
        print(f"error: none of the {len(cases)} run(s) finished; first error: {next(iter(errors.values()), '-')}",
              file=sys.stderr)
        return 1
    if args.param:
        table.insert(0, "parameter", args.param)
        table = table.rename(columns={f"level_{args.param}": "level"})
        plot_table = table.rename(columns={"level": f"level_{args.param}"})
    else:
        plot_table = table
    table.to_csv(out / "sweep.csv", index=False)
    summary = {"runs": len(cases), "finished": len(rows), "errors": errors}
    if args.monte_carlo and len(rows):
        ok = int((~table["failed"].astype(bool)).sum())
        summary["success_rate"] = ok / len(table)
        summary["success_rate_95ci"] = wilson_interval(ok, len(table))
        summary["payload_kg"] = {k: float(v) for k, v in table["payload_kg"].describe().items()}
        if args.sobol and len(rows) == len(cases):
            n, d = args.monte_carlo, len(dists)
            y = table.sort_values("index")["payload_kg"].to_numpy()
            first, total = sobol_indices(y[:n], y[n:2 * n], [y[(2 + j) * n:(3 + j) * n] for j in range(d)])
            summary["sobol_payload"] = {dists[j][0]: {"first_order": float(first[j]), "total": float(total[j])}
                                        for j in range(d)}
    _plots(out, plot_table, rows, args.param)
    if args.monte_carlo and len(rows):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, len(dists) + 1, figsize=(4 * (len(dists) + 1), 3.6))
        axes = np.atleast_1d(axes)
        axes[0].hist(table["payload_kg"], bins=20)
        axes[0].set(xlabel="payload [kg]", ylabel="runs", title="payload distribution")
        for ax, (name, *_rest) in zip(axes[1:], dists):
            ok = ~table["failed"].astype(bool)
            ax.scatter(table.loc[ok, f"level_{name}"], table.loc[ok, "payload_kg"], s=8, c="tab:blue", label="reaches orbit")
            ax.scatter(table.loc[~ok, f"level_{name}"], table.loc[~ok, "payload_kg"], s=10, c="tab:red", marker="x",
                       label="failed")
            ax.set(xlabel=f"{name.replace('_', ' ')} [{catalogue.get(name).unit}]", ylabel="payload [kg]")
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "monte_carlo.png", dpi=120)
        plt.close(fig)
    from nasp_drake.runtime.records import fingerprints, versions
    (out / "run.json").write_text(json.dumps({"argv": sys.argv if argv is None else argv, "seed": args.seed,
                                              "decision": base["decision"], "launch_time_s": launch_time,
                                              "distributions": dists, "summary": summary, "versions": versions(),
                                              "failure_rule": base["failure_rule"], "duration_s": base["duration_s"],
                                              "scenario": base["scenario"],
                                              "from_run": str(args.from_run) if args.from_run else None,
                                              "code_fingerprint": fingerprints(tables),
                                              "started_unix": started, "finished_unix": time.time()}, indent=2,
                                             default=float) + "\n")
    # the result, also under --quiet (which silences progress only): one line per level, or the Monte-Carlo summary
    if args.param:
        for _, r in table.sort_values("level").iterrows():
            verdict = (f"FAILED ({r['failure_reason'] or r['termination_reason']})" if r["failed"] else
                       f"payload {r['payload_kg']:,.0f} kg, f2 {r['f2']:.4f}")
            print(f"{args.param} = {r['level']:g} {catalogue.get(args.param).unit}: {r['termination_reason']}, {verdict}")
        for index, message in errors.items():
            print(f"case {index}: error: {message}")
    if args.monte_carlo or not args.quiet:
        print(json.dumps(summary, indent=2, default=float))
    return 0 if not errors else 1


if __name__ == "__main__":
    sys.exit(main())
