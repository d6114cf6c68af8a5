"""The launch-window report of a campaign (thesis chapter 8: Tables 8.15-8.16, Fig 8.26): discovery of its runs,
selection, re-flight of the selections, tables and plots. The command is ``python -m nasp_drake.report``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .pareto import feasible, feasible_mask, knee, pareto_front

#: thesis Table 8.15, available payload [kg] of the selected individual per launch time [s]
THESIS_PAYLOAD_KG = {0: 5106.0, 1800: 4392.0, -1800: 4089.0, 3600: 3426.0, -3600: 3554.0, 7200: 772.0, -7200: 1514.0}
#: thesis Table 8.16, delta-V budget [m/s] of the selected individuals (ideal, circ, drag, grav, thrust, initial, total)
THESIS_BUDGET_MS = {
    0: (11289, 108, 3241, 540, 273, 170, 7512), 1800: (11331, 151, 3284, 554, 301, 170, 7514),
    -1800: (11172, 183, 3170, 563, 279, 170, 7514), 3600: (11395, 135, 3295, 549, 342, 170, 7514),
    -3600: (11560, 138, 3419, 553, 382, 170, 7513), 7200: (11848, 164, 3564, 614, 490, 170, 7514),
    -7200: (11781, 196, 3628, 549, 458, 170, 7512),
}
THESIS_BUDGET_COLUMNS = ("ideal", "circularisation", "drag", "gravity", "thrust", "initial", "total")
#: thesis 8.3.4: individuals with a target-orbit objective above 0.02 "do not properly manipulate the RAAN";
#: the selection (the payload of Table 8.15) is made among the feasible individuals at or below it
ACCURATE_F2 = 0.02
#: default tolerances of the selection: the most payload among the feasible ascents whose orbit plane is within
#: these of the target plane (node, inclination); the thesis's knee at f2 <= 0.02 is kept beside it
NODE_TOLERANCE_DEG = 0.25
INCLINATION_TOLERANCE_DEG = 0.1
#: the outcome columns a selection needs; CSVs of older versions lack them and are flown again for them
ACCURACY_COLUMNS = ("node_error_deg", "inclination_error_deg", "exact_orbit_payload_kg", "perigee_altitude_m")


class ReportError(Exception):
    """A campaign directory the report cannot read (the message says why)."""


def _launch_time_of(path: Path) -> float:
    name = path.name
    if not (name.startswith("t0_") and name.endswith("s")):
        raise ReportError(f"{path}: not a launch-time directory (expected t0_<seconds>s)")
    return float(name[3:-1])


def discover_runs(campaign: Path) -> pd.DataFrame:
    """One row per (launch time, seed) run directory: its state (finished, interrupted, empty) and files."""
    campaign = Path(campaign)
    if not campaign.is_dir():
        raise ReportError(f"{campaign}: no such campaign directory")
    rows = []
    for t0_dir in sorted(campaign.glob("t0_*s")):
        t0 = _launch_time_of(t0_dir)
        for seed_dir in sorted(t0_dir.glob("seed_*")):
            meta = {}
            if (seed_dir / "run.json").exists():
                try:
                    meta = json.loads((seed_dir / "run.json").read_text())
                except json.JSONDecodeError as exc:
                    raise ReportError(f"{seed_dir / 'run.json'}: unreadable ({exc})") from None
            gens = sorted((seed_dir / "generations").glob("gen_*.csv"))
            finished = bool(meta.get("finished_unix")) and (seed_dir / "front.csv").exists()
            state = "finished" if finished else ("interrupted" if gens else "empty")
            refined = sorted(p.stem.removeprefix("refine_") for p in seed_dir.glob("refine_*.csv"))
            rows.append({"launch_time_s": t0, "seed": seed_dir.name.removeprefix("seed_"), "dir": seed_dir,
                         "state": state, "generations": int(gens[-1].stem.removeprefix("gen_")) if gens else 0,
                         "meta": meta,
                         "refined": ", ".join(refined) if refined else "no"})
    if not rows:
        raise ReportError(f"{campaign}: holds no run (expected t0_<t0>s/seed_<seed>/ directories from "
                          f"python -m nasp_drake.optimize)")
    return pd.DataFrame(rows)


def run_individuals(run_dir: Path) -> pd.DataFrame:
    """All individuals a run offers: its front (or newest generation when interrupted) and refinement points."""
    run_dir = Path(run_dir)
    parts = []
    gens = sorted((run_dir / "generations").glob("gen_*.csv"))
    if gens:
        df = pd.read_csv(gens[-1])
        df["source"] = gens[-1].stem
        parts.append(df)
    if (run_dir / "front.csv").exists():
        df = pd.read_csv(run_dir / "front.csv")
        df["source"] = "front"
        parts.append(df)
    for path in sorted(run_dir.glob("refine_*.csv")):
        df = pd.read_csv(path)
        df["source"] = path.stem
        parts.append(df)
    if not parts:
        return pd.DataFrame()
    return pd.concat(parts, ignore_index=True)










def fly_selected(row: pd.Series, record, vehicle):
    """The selected individual flown again on the fast path with its run's own settings (campaign.runs)."""
    from ..simulation.evaluate import evaluate
    from .runs import decision_of

    return evaluate(decision_of(record, row), record.scenario, vehicle, trajectory=True, log_every=10)


def _with_accuracy(individuals: pd.DataFrame, records: dict, vehicles) -> pd.DataFrame:
    """``individuals`` with the accuracy columns: feasible rows of CSVs written before those columns existed are
    flown again (fast path, each with its own run's settings); the others keep what their CSV says."""
    from ..simulation.evaluate import evaluate_batch
    from .runs import decision_of

    if individuals.empty or all(c in individuals.columns for c in ACCURACY_COLUMNS):
        return individuals
    out = individuals.copy()
    for column in ACCURACY_COLUMNS:
        if column not in out.columns:
            out[column] = np.nan
    out["accuracy_source"] = ""
    for seed, rows in out[feasible_mask(out)].groupby("seed"):
        record = records[seed]
        results = evaluate_batch([decision_of(record, r) for _, r in rows.iterrows()], record.scenario,
                                 vehicles(record))
        for index, result in zip(rows.index, results):
            for key, value in result.outcome_row().items():
                if key in ACCURACY_COLUMNS:
                    out.at[index, key] = value
            out.at[index, "accuracy_source"] = "flown again (its CSV predates the accuracy columns)"
    return out


def build_report(campaign: Path, out: Path | None = None, simulate: bool = True, table_dir=None,
                 quiet: bool = False, node_tolerance_deg: float = NODE_TOLERANCE_DEG,
                 inclination_tolerance_deg: float = INCLINATION_TOLERANCE_DEG) -> dict:
    """Write the report of ``campaign`` into ``out`` (default campaign/report); returns the tables.

    Per launch time the selection is the feasible ascent (all seeds merged) with the most payload whose node and
    inclination errors are within the tolerances [deg]; it is flown again with its run's own settings
    (campaign.runs) for its trajectory, maxima and delta-V budget, and its decision vector is written beside the
    report with the ``simulate`` command that flies it."""
    from ..model.node_change import satellite_node_change
    from .runs import RunRecordError, read_run, run_tables, scenario_summary, simulate_command, write_decision

    for name, value in (("--node-tolerance-deg", node_tolerance_deg),
                        ("--inclination-tolerance-deg", inclination_tolerance_deg)):
        if not (math.isfinite(value) and 0.0 < value <= 180.0):
            raise ReportError(f"{name} must be in (0, 180] deg, got {value:g}")

    campaign = Path(campaign)
    out = Path(out) if out is not None else campaign / "report"
    runs = discover_runs(campaign)
    out.mkdir(parents=True, exist_ok=True)
    loaded = {}

    def vehicles(record):
        from ..model.vehicle.data import load_vehicle
        try:
            folder = run_tables(record, table_dir)
        except RunRecordError as exc:
            raise ReportError(str(exc)) from None
        if folder not in loaded:
            loaded[folder] = load_vehicle(folder)
        return loaded[folder]

    payload_rows, budget_rows, selected_rows, fronts, trajectories = [], [], [], {}, {}
    for t0, group in runs.groupby("launch_time_s", sort=True):
        records, parts = {}, []
        for _, run in group.iterrows():
            if not run["meta"]:
                continue
            try:
                records[run["seed"]] = read_run(run["dir"])
            except RunRecordError as exc:
                raise ReportError(str(exc)) from None
            part = run_individuals(run["dir"])
            if not part.empty:
                parts.append(part.assign(seed=run["seed"], run_dir=str(run["dir"])))
        individuals = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
        first = next(iter(records.values()), None)
        names = list(first.decision_names) if first is not None else []
        lateral = bool(first.lateral) if first is not None else True
        if not individuals.empty and names:
            # a run's front repeats members of its last generation: count each decision once
            individuals = individuals.drop_duplicates(subset=names + ["seed"]).reset_index(drop=True)
        if simulate:
            individuals = _with_accuracy(individuals, records, vehicles)
        front = pareto_front(individuals, names) if not individuals.empty else individuals
        fronts[t0] = (individuals, front)
        ok = feasible(individuals) if not individuals.empty else individuals
        thesis = THESIS_PAYLOAD_KG.get(int(t0))
        row = {"launch_time_s": t0, "runs": len(group), "finished_runs": int((group["state"] == "finished").sum()),
               "generations": int(group["generations"].max()), "evaluated": len(individuals), "feasible": len(ok),
               "front_size": len(front), "thesis_payload_kg": thesis, "node_tolerance_deg": node_tolerance_deg,
               "inclination_tolerance_deg": inclination_tolerance_deg, "within_tolerance": 0,
               "selected_payload_kg": float("nan"), "selected_exact_orbit_payload_kg": float("nan"),
               "best_payload_kg": float("nan"), "best_payload_f2": float("nan"),
               "thesis_knee_payload_kg": float("nan"), "thesis_knee_f2": float("nan"), "accurate": 0}
        if not ok.empty:
            best = ok.sort_values("payload_kg").iloc[-1]
            row.update(best_payload_kg=float(best["payload_kg"]), best_payload_f2=float(best["f2"]))
        # the thesis's selection (8.3.3-8.3.4), for the like-for-like comparison: the knee of the accurate front
        accurate = front[front["f2"] <= ACCURATE_F2] if not front.empty else front
        row["accurate"] = len(accurate)
        if not accurate.empty:
            knee_row = knee(accurate)
            row.update(thesis_knee_payload_kg=float(knee_row["payload_kg"]), thesis_knee_f2=float(knee_row["f2"]))
            for key in ("node_error_deg", "inclination_error_deg", "perigee_altitude_m"):
                if key in knee_row:
                    row[f"thesis_knee_{key}"] = float(knee_row[key])
        if ok.empty or "node_error_deg" not in ok.columns:
            payload_rows.append(row)
            continue
        within = ok["inclination_error_deg"].abs() <= inclination_tolerance_deg
        if lateral:
            within &= ok["node_error_deg"].abs() <= node_tolerance_deg
        candidates = ok[within.fillna(False).to_numpy(dtype=bool)]
        row["within_tolerance"] = len(candidates)
        if candidates.empty:
            payload_rows.append(row)
            continue
        choice = candidates.sort_values("payload_kg", kind="stable").iloc[-1]
        record = records[choice["seed"]]
        row.update(selected_payload_kg=float(choice["payload_kg"]),
                   selected_exact_orbit_payload_kg=float(choice["exact_orbit_payload_kg"]),
                   selected_f1=float(choice["f1"]), selected_f2=float(choice["f2"]), selected_seed=choice["seed"],
                   node_error_deg=float(choice["node_error_deg"]),
                   inclination_error_deg=float(choice["inclination_error_deg"]),
                   perigee_km=float(choice["perigee_altitude_m"]) / 1e3)
        for key in ("payload_thesis_insertion_kg", "payload_true_insertion_kg"):
            if key in choice:
                row[f"selected_{key}"] = float(choice[key])
        decision_file = out / f"selected_t0_{t0:g}s.json"
        from .runs import decision_of
        write_decision(decision_file, decision_of(record, choice))
        command = simulate_command(record.run_dir, decision_file, out=f"runs/reflown_t0_{t0:g}s")
        selected = {"launch_time_s": t0, **{k: choice[k] for k in choice.index}, "simulate_command": command,
                    "settings": scenario_summary(record.scenario), "settings_source": record.source}
        if simulate:
            result = fly_selected(choice, record, vehicles(record))
            trajectories[t0] = result.trajectory
            row.update(reflown_payload_kg=float(result.payload_kg), reflown_reason=result.termination_reason,
                       reflown_node_error_deg=float(result.node_error_deg),
                       max_dynamic_pressure_kpa=result.max_dynamic_pressure_pa / 1e3,
                       max_heat_flux_kwm2=result.max_heat_flux_wm2 / 1e3,
                       max_axial_acceleration_g0=result.max_axial_acceleration_g0)
            budget = result.delta_v_budget
            if budget:
                b = {"launch_time_s": t0, **budget}
                tb = THESIS_BUDGET_MS.get(int(t0))
                if tb:
                    b.update({f"thesis_{c}_ms": v for c, v in zip(THESIS_BUDGET_COLUMNS, tb)})
                budget_rows.append(b)
        selected_rows.append(selected)
        payload_rows.append(row)

    payload = pd.DataFrame(payload_rows)
    if not payload.empty and 0.0 in set(payload["launch_time_s"]):
        ref = payload.loc[payload["launch_time_s"] == 0.0, "selected_payload_kg"].iloc[0]
        payload["payload_cost_kg"] = ref - payload["selected_payload_kg"]
    budget = pd.DataFrame(budget_rows)
    selected = pd.DataFrame(selected_rows)
    raan = pd.DataFrame([satellite_node_change(t0) for t0 in sorted(set(runs["launch_time_s"]) | set(THESIS_PAYLOAD_KG))])
    raan = raan.merge(payload[["launch_time_s", "payload_cost_kg"]] if "payload_cost_kg" in payload else
                      payload[["launch_time_s"]], on="launch_time_s", how="left")
    raan["thesis_payload_cost_kg"] = [THESIS_PAYLOAD_KG[0] - THESIS_PAYLOAD_KG[int(t)] if int(t) in THESIS_PAYLOAD_KG
                                      else float("nan") for t in raan["launch_time_s"]]
    payload.to_csv(out / "payload.csv", index=False)
    budget.to_csv(out / "budget.csv", index=False)
    selected.to_csv(out / "selected.csv", index=False)
    raan.to_csv(out / "raan_comparison.csv", index=False)
    _plots(out, payload, budget, raan, fronts, trajectories)
    (out / "report.md").write_text(_markdown(campaign, runs, payload, budget, raan, selected))
    if not quiet:
        print(f"report of {len(runs)} run(s) at {payload['launch_time_s'].nunique()} launch time(s) -> {out / 'report.md'}")
    return {"runs": runs, "payload": payload, "budget": budget, "raan": raan, "selected": selected}


def _fmt(v, digits=0):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:,.{digits}f}"


def _markdown(campaign, runs, payload, budget, raan, selected) -> str:
    tol_node = payload["node_tolerance_deg"].iloc[0] if not payload.empty else NODE_TOLERANCE_DEG
    tol_incl = payload["inclination_tolerance_deg"].iloc[0] if not payload.empty else INCLINATION_TOLERANCE_DEG
    lines = [f"# Launch-window report: `{campaign}`", "",
             "Made by `python -m nasp_drake.report` from the run directories listed below; thesis numbers from "
             "de Vries (2022) Tables 8.15 (payload) and 8.16 (delta-V budget). Payload = propellant left after the "
             "insertion burn at 120 km (eq 8.2) with the run's insertion rule (true: onto the circular orbit; thesis: "
             "along the velocity, eq 5.23); only ascents that reach 120 km and are not failed count.", "",
             "## Runs", "", "| launch time [s] | seed | state | generations | refined |", "|---|---|---|---|---|"]
    for _, r in runs.sort_values(["launch_time_s", "seed"]).iterrows():
        lines.append(f"| {r['launch_time_s']:g} | {r['seed']} | {r['state']} | {r['generations']} | {r['refined']} |")
    lines += ["", "## Payload per launch time (thesis Table 8.15)", "",
              f"Selected: of the feasible ascents of all seeds whose orbit is within {tol_node:g} deg of the target "
              f"node and {tol_incl:g} deg of the target inclination, the one with the most payload. Exact orbit: its "
              "payload less the propellant a 450 s burn spends to turn its plane onto the target plane (thesis eqs "
              "8.9-8.10, node and inclination together). Thesis knee: the thesis's own selection (8.3.3-8.3.4), the "
              f"knee of the front members with f2 <= {ACCURATE_F2}, which admits node errors of several degrees, for "
              "the like-for-like comparison; its perigee shows whether its orbit is one.", "",
              "| launch time [s] | feasible / evaluated | within tolerance | selected payload [kg] | exact orbit [kg] | "
              "node error [deg] | inclination error [deg] | perigee [km] | max q [kPa] | max heat flux [kW/m^2] | "
              "max axial [g0] | thesis knee [kg] (f2; node error [deg]; perigee [km]) | thesis [kg] | "
              "exact orbit - thesis [kg] |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in payload.iterrows():
        thesis = r.get("thesis_payload_kg")
        exact = r.get("selected_exact_orbit_payload_kg", float("nan"))
        diff = exact - thesis if thesis is not None and not pd.isna(thesis) else float("nan")
        knee_perigee = r.get("thesis_knee_perigee_altitude_m", float("nan")) / 1e3
        lines.append(
            f"| {r['launch_time_s']:g} | {int(r['feasible'])} / {int(r['evaluated'])} | {int(r['within_tolerance'])} | "
            f"{_fmt(r['selected_payload_kg'])} | {_fmt(exact)} | {_fmt(r.get('node_error_deg', float('nan')), 3)} | "
            f"{_fmt(r.get('inclination_error_deg', float('nan')), 3)} | {_fmt(r.get('perigee_km', float('nan')), 1)} | "
            f"{_fmt(r.get('max_dynamic_pressure_kpa', float('nan')), 1)} | "
            f"{_fmt(r.get('max_heat_flux_kwm2', float('nan')))} | "
            f"{_fmt(r.get('max_axial_acceleration_g0', float('nan')), 3)} | "
            f"{_fmt(r['thesis_knee_payload_kg'])} ({_fmt(r['thesis_knee_f2'], 4)}; "
            f"{_fmt(r.get('thesis_knee_node_error_deg', float('nan')), 2)}; {_fmt(knee_perigee, 1)}) | "
            f"{_fmt(thesis)} | {_fmt(diff)} |")
    if not selected.empty:
        lines += ["", "## Re-flying a selection", "",
                  "Each selection's decision vector is written beside this report (`selected_t0_<t0>s.json`); the "
                  "command flies it again with every setting of its run (run.json), on the fast path:", ""]
        for _, s in selected.iterrows():
            lines += [f"- t0 = {s['launch_time_s']:g} s (seed {s['seed']}; {s['settings']}):", "",
                      f"  `{s['simulate_command']}`", ""]
    if not budget.empty:
        lines += ["", "## Delta-V budget of the selected individuals (thesis Table 8.16)", "",
                  "Ours in the ground frame (the thesis's: drag along the air velocity, initial = ground speed); "
                  "thrust loss as the speed it costs, int (T/m)(1 - cos(alpha + eps_T)) dt, and as printed in eq 8.5, "
                  "int (T/m) sin(alpha + eps_T) dt; the rotation term is the centrifugal acceleration along the "
                  "ground velocity, which the thesis's list omits. Closure: budget total against the speed after "
                  "circularisation (ground and inertial). Thesis values in brackets.", "",
                  "| launch time [s] | ideal | circ. | drag | gravity | thrust (cos) | thrust (eq 8.5) | rotation | "
                  "initial | total | speed after circ. | closure ground | closure inertial |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for _, b in budget.iterrows():
            def both(key, thesis_key):
                t = b.get(f"thesis_{thesis_key}_ms")
                return f"{_fmt(b[key])} ({_fmt(t)})" if t is not None and not pd.isna(t) else _fmt(b[key])
            lines.append(
                f"| {b['launch_time_s']:g} | {both('dv_ideal_ms', 'ideal')} | {both('dv_circularisation_ms', 'circularisation')} | "
                f"{both('dv_drag_ms', 'drag')} | {both('dv_gravity_ms', 'gravity')} | {_fmt(b['dv_thrust_loss_ms'])} | "
                f"{both('dv_thrust_loss_printed_ms', 'thrust')} | {_fmt(b['dv_rotation_ms'])} | "
                f"{both('dv_initial_ground_ms', 'initial')} | {both('dv_total_ground_ms', 'total')} | "
                f"{_fmt(b['final_ground_speed_ms'])} | {b['closure_ground_rel'] * 100:+.3f} % | "
                f"{b['closure_inertial_rel'] * 100:+.3f} % |")
    lines += ["", "## Node change: space plane against a satellite in orbit (thesis eqs 8.9-8.10, Fig 8.26)", "",
              "Node shift = omega_E t0. Satellite: 5,100 kg in the circular 120 km, 45 deg orbit, impulsive burn "
              "(eq 8.9), propellant by the rocket equation (eq 8.10, corrected). Space plane: payload at t0 = 0 "
              "minus payload at t0.", "",
              "| launch time [s] | node shift [deg] | satellite dV [m/s] | satellite propellant Isp 300 s [kg] | "
              "Isp 450 s [kg] | space plane payload cost [kg] | thesis space plane [kg] |", "|---|---|---|---|---|---|---|"]
    for _, r in raan.iterrows():
        lines.append(f"| {r['launch_time_s']:g} | {r['node_shift_deg']:+.2f} | {_fmt(r['satellite_delta_v_ms'])} | "
                     f"{_fmt(r['satellite_propellant_isp300_kg'])} | {_fmt(r['satellite_propellant_isp450_kg'])} | "
                     f"{_fmt(r.get('payload_cost_kg', float('nan')))} | {_fmt(r['thesis_payload_cost_kg'])} |")
    lines += ["", "Files: payload.csv, budget.csv, raan_comparison.csv, selected.csv; plots payload_vs_launch_time.png, "
              "fronts.png, altitude_velocity.png, raan_comparison.png, budget.png.", ""]
    return "\n".join(lines)


def _plots(out, payload, budget, raan, fronts, trajectories):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    th = sorted(THESIS_PAYLOAD_KG)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot([t / 3600 for t in th], [THESIS_PAYLOAD_KG[t] for t in th], "s--", c="0.4", label="thesis Table 8.15")
    p = payload.sort_values("launch_time_s")
    ax.plot(p["launch_time_s"] / 3600, p["selected_payload_kg"], "o-", c="C0",
            label="nasp_drake, selected (within the node and inclination tolerances)")
    ax.plot(p["launch_time_s"] / 3600, p["selected_exact_orbit_payload_kg"], "v-.", c="C2",
            label="nasp_drake, selected, to the exact target orbit")
    ax.plot(p["launch_time_s"] / 3600, p["thesis_knee_payload_kg"], "x:", c="C3",
            label=f"nasp_drake, thesis knee (f2 <= {ACCURATE_F2})")
    if "best_payload_kg" in p:
        ax.plot(p["launch_time_s"] / 3600, p["best_payload_kg"], "^:", c="C1", label="nasp_drake, most efficient feasible, any f2 (node not moved)")
    ax.set(xlabel="launch time t0 [h]", ylabel="available payload [kg]", title="Payload per launch time")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "payload_vs_launch_time.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, (t0, (individuals, front)) in enumerate(sorted(fronts.items())):
        ok = feasible(individuals) if not individuals.empty else individuals
        if not ok.empty:
            ax.scatter(ok["f1"], ok["f2"], s=6, c=f"C{k % 10}", alpha=0.25)
        if not front.empty:
            ax.plot(front["f1"], front["f2"], "o-", ms=3, c=f"C{k % 10}", label=f"t0 = {t0:g} s")
    ax.set(xlabel="f1, normalised propellant (eq 5.17)", ylabel="f2, target-orbit objective (eq 5.30)",
           title="Pareto fronts (lines) over feasible individuals (dots)")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fronts.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, (t0, traj) in enumerate(sorted(trajectories.items())):
        if traj is None or traj.empty:
            continue
        # the air is at rest in the rotating frame: the airspeed is the ground speed, the speed of the limit lines
        ax.plot(traj["velocity_ground_ms"] / 1e3, traj["altitude_m"] / 1e3, c=f"C{k % 10}", lw=1, label=f"t0 = {t0:g} s")
    from .plots import constraint_speed_lines
    h = np.linspace(0.0, 80e3, 161)
    v_q, v_heat = constraint_speed_lines(h)
    ax.plot(v_q / 1e3, h / 1e3, "k--", lw=1, label="q = 95 kPa")
    ax.plot(v_heat / 1e3, h / 1e3, "r--", lw=1, label="heat flux 8000 kW/m^2")
    ax.set(xlabel="airspeed [km/s]", ylabel="altitude [km]", xlim=(0, 8.5), ylim=(0, 125),
           title="Selected individuals with the limits (same speed as the limits: airspeed)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "altitude_velocity.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    r = raan.sort_values("node_shift_deg")
    for col, style, lab in (("satellite_propellant_isp300_kg", "C3-", "satellite, Isp 300 s"),
                            ("satellite_propellant_isp450_kg", "C2-", "satellite, Isp 450 s")):
        ax.plot(r["node_shift_deg"], r[col], style, label=lab)
    ax.plot(r["node_shift_deg"], r["thesis_payload_cost_kg"], "s--", c="0.4", label="space plane, thesis")
    if "payload_cost_kg" in r:
        ax.plot(r["node_shift_deg"], r["payload_cost_kg"], "o", c="C0", label="space plane, nasp_drake")
    ax.set(xlabel="node shift omega_E t0 [deg]", ylabel="propellant or payload [kg]",
           title="Node change: in orbit (eqs 8.9-8.10) against the space plane")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "raan_comparison.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4.5))
    if not budget.empty:
        b = budget.sort_values("launch_time_s")
        x = np.arange(len(b))
        labels = [f"{t:g}" for t in b["launch_time_s"]]
        gains = (("dv_initial_ground_ms", "initial"), ("dv_ideal_ms", "ideal"), ("dv_circularisation_ms", "circularisation"),
                 ("dv_rotation_ms", "rotation"))
        losses = (("dv_drag_ms", "drag"), ("dv_gravity_ms", "gravity"), ("dv_thrust_loss_ms", "thrust (cos)"))
        bottom = np.zeros(len(b))
        for k, (col, lab) in enumerate(gains):
            ax.bar(x - 0.2, b[col], 0.38, bottom=bottom, label=lab, color=f"C{k}")
            bottom += b[col].to_numpy()
        bottom = np.zeros(len(b))
        for k, (col, lab) in enumerate(losses):
            ax.bar(x + 0.2, b[col], 0.38, bottom=bottom, label=lab, color=f"C{k + 4}")
            bottom += b[col].to_numpy()
        ax.plot(x + 0.2, b["dv_total_ground_ms"] + bottom, "k_", ms=20, mew=2, label="gains (left) = losses + final")
        ax.set_xticks(x, labels)
    ax.set(xlabel="launch time [s]", ylabel="delta V [m/s]", title="Delta-V budget (left: gains, right: losses)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "budget.png", dpi=120)
    plt.close(fig)
