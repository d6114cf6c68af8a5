"""Report of a launch-window campaign by continuation (nasp_drake.campaign.window): thesis Table 8.15 per seed and
their median, Table 8.16 for the selections, payload against launch time with the seeds' spread, the convergence
of each chain, and the node-change cost against the satellite's (thesis Fig 8.26).

Written by ``python -m nasp_drake.window`` at the end of a campaign, or again from its run directory with
``python -m nasp_drake.window --report-only --out DIR``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .pareto import feasible_mask, knee
from .report import ACCURATE_F2, THESIS_BUDGET_COLUMNS, THESIS_BUDGET_MS, THESIS_PAYLOAD_KG
from .window import WindowSettings, flown_points, run_dir, within_tolerances


def seed_spread_kg(values) -> float:
    """Largest minus smallest of the seeds' payloads (nan where a seed found none)."""
    v = np.asarray(values, dtype=float)
    return float(v.max() - v.min()) if len(v) and np.isfinite(v).all() else math.nan


def agreement_limit_kg(median_kg: float) -> float:
    """The seeds agree when their payloads lie within max(150 kg, 3 % of the median) of each other."""
    return max(150.0, 0.03 * abs(median_kg)) if math.isfinite(median_kg) else math.nan


def per_launch_time(seeds: pd.DataFrame) -> pd.DataFrame:
    """Table 8.15 per launch time: median over seeds, spread, agreement, thesis value."""
    rows = []
    for t0, g in seeds.groupby("launch_time_s", sort=True):
        exact = g["exact_orbit_payload_kg"].to_numpy(dtype=float)
        median = float(np.median(exact)) if np.isfinite(exact).all() else math.nan
        spread = seed_spread_kg(exact)
        thesis = THESIS_PAYLOAD_KG.get(int(t0))
        rows.append({"launch_time_s": float(t0), "seeds": len(g), "seeds_with_selection": int(np.isfinite(exact).sum()),
                     "median_exact_orbit_payload_kg": median,
                     "median_payload_kg": float(np.median(g["payload_kg"])) if np.isfinite(exact).all() else math.nan,
                     "median_payload_thesis_insertion_kg": float(np.median(g["payload_thesis_insertion_kg"]))
                     if np.isfinite(exact).all() else math.nan,
                     "seed_spread_kg": spread, "agreement_limit_kg": agreement_limit_kg(median),
                     "seeds_agree": bool(spread <= agreement_limit_kg(median)) if math.isfinite(spread) else False,
                     "thesis_payload_kg": thesis if thesis is not None else math.nan,
                     "median_minus_thesis_kg": median - thesis if thesis is not None else math.nan,
                     "median_ascents_flown": float(np.median(g["ascents_flown"]))})
    return pd.DataFrame(rows)


def monotone_violations(table: pd.DataFrame) -> list[str]:
    """Where the median exact-orbit payload increases with |t0| on one side by more than the seeds' spread."""
    out = []
    for sign in (1, -1):
        side = table[(np.sign(table["launch_time_s"]) == sign) | (table["launch_time_s"] == 0)]
        side = side.assign(a=side["launch_time_s"].abs()).sort_values("a")
        prev = None
        for _, r in side.iterrows():
            if prev is not None and math.isfinite(r["median_exact_orbit_payload_kg"]) and \
                    math.isfinite(prev["median_exact_orbit_payload_kg"]):
                rise = r["median_exact_orbit_payload_kg"] - prev["median_exact_orbit_payload_kg"]
                allowed = max(r["seed_spread_kg"], prev["seed_spread_kg"], 0.0)
                if rise > allowed:
                    out.append(f"{prev['launch_time_s']:+g} -> {r['launch_time_s']:+g} s: +{rise:,.0f} kg "
                               f"(spread {allowed:,.0f} kg)")
            prev = r
    return out


def convergence_curves(root: Path, seeds: pd.DataFrame, settings: WindowSettings) -> pd.DataFrame:
    """Best exact-orbit payload within the tolerances against ascents flown, per launch time and seed (generation
    files at pop x (g + 1) ascents each, then the Sobol sample and the local searches in the order flown)."""
    rows = []
    for (t0, seed), _ in seeds.groupby(["launch_time_s", "seed"]):
        d = run_dir(root, t0, seed)
        meta = json.loads((d / "run.json").read_text())
        pop = meta["config"]["population"]
        flown, best = len(meta.get("initial_individuals", {}).get("x", [])), -math.inf
        table = flown_points(d)
        for stage, part in table.groupby("stage", sort=False):
            ok = within_tolerances(part, settings)
            vals = np.where(ok, part["exact_orbit_payload_kg"].to_numpy(dtype=float), -math.inf)
            if stage.startswith("gen_"):
                flown += pop
                best = max(best, float(vals.max()) if len(vals) else -math.inf)
                rows.append((t0, seed, flown, best))
            else:
                for v in vals:
                    flown += 1
                    best = max(best, float(v))
                    rows.append((t0, seed, flown, best))
    out = pd.DataFrame(rows, columns=["launch_time_s", "seed", "ascents_flown", "best_exact_orbit_payload_kg"])
    out["best_exact_orbit_payload_kg"] = out["best_exact_orbit_payload_kg"].where(
        np.isfinite(out["best_exact_orbit_payload_kg"]))
    return out


def thesis_knee(directory: Path) -> dict:
    """The thesis's own selection (8.3.3), for the like-for-like comparison: the knee of the run's MOEA/D front
    (``front_global.csv``) among its feasible members with f2 <= 0.02; {} where there is none."""
    path = Path(directory) / "front_global.csv"
    if not path.is_file():
        return {}
    front = pd.read_csv(path)
    if front.empty or "f2" not in front:
        return {}
    front = front[feasible_mask(front) & (front["f2"].to_numpy(dtype=float) <= ACCURATE_F2)]
    if front.empty:
        return {}
    k = knee(front)
    return {"thesis_knee_payload_kg": float(k["payload_kg"]), "thesis_knee_exact_orbit_payload_kg":
            float(k.get("exact_orbit_payload_kg", math.nan)), "thesis_knee_f2": float(k["f2"]),
            "thesis_knee_node_error_deg": float(k.get("node_error_deg", math.nan)),
            "thesis_knee_perigee_km": float(k.get("perigee_altitude_m", math.nan)) / 1e3}


def _fmt(v, digits=0):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:,.{digits}f}"


def build(root: Path, out: Path, settings: WindowSettings, seeds: pd.DataFrame, wall_s: float | None = None,
          fly_budget: bool = True) -> dict:
    """Write seeds.csv, payload.csv, convergence.csv, budget.csv, report.md and the plots into ``out``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..model.node_change import satellite_node_change
    from .runs import decision_of, read_run, simulate_command, write_decision

    root, out = Path(root), Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = seeds.copy()
    commands, budget_rows = [], []
    for i, r in seeds.iterrows():
        if not math.isfinite(r["exact_orbit_payload_kg"]):
            commands.append("")
            continue
        record = read_run(run_dir(root, r["launch_time_s"], r["seed"]))
        path = out / f"selected_t0_{r['launch_time_s']:g}s_seed_{int(r['seed'])}.json"
        write_decision(path, decision_of(record, r))
        commands.append(simulate_command(record.run_dir, path, out=f"runs/reflown_t0_{r['launch_time_s']:g}s_seed_{int(r['seed'])}"))
    seeds["simulate_command"] = commands
    knees = [thesis_knee(run_dir(root, r["launch_time_s"], r["seed"])) for _, r in seeds.iterrows()]
    for key in ("thesis_knee_payload_kg", "thesis_knee_exact_orbit_payload_kg", "thesis_knee_f2",
                "thesis_knee_node_error_deg", "thesis_knee_perigee_km"):
        seeds[key] = [k.get(key, math.nan) for k in knees]
    seeds.to_csv(out / "seeds.csv", index=False)
    # one selection per launch time for what reads one (sensitivity.report, simulate examples): the seed with the
    # median exact-orbit payload, as selected_t0_<t>s.json and a row of selected.csv
    chosen = []
    for t0, g in seeds.groupby("launch_time_s", sort=True):
        g = g[np.isfinite(g["exact_orbit_payload_kg"])].sort_values(["exact_orbit_payload_kg", "seed"])
        if g.empty:
            continue
        r = g.iloc[(len(g) - 1) // 2]
        record = read_run(run_dir(root, t0, r["seed"]))
        write_decision(out / f"selected_t0_{t0:g}s.json", decision_of(record, r))
        chosen.append(r)
    pd.DataFrame(chosen).to_csv(out / "selected.csv", index=False)
    table = per_launch_time(seeds)
    table.to_csv(out / "payload.csv", index=False)
    curves = convergence_curves(root, seeds, settings)
    curves.to_csv(out / "convergence.csv", index=False)

    # Table 8.16 for the selection of each launch time (the seed with the median exact-orbit payload)
    if fly_budget:
        from ..model.vehicle.data import load_vehicle
        from ..simulation.evaluate import evaluate
        from .runs import run_tables
        vehicles = {}
        for t0, g in seeds.groupby("launch_time_s", sort=True):
            g = g[np.isfinite(g["exact_orbit_payload_kg"])]
            if g.empty:
                continue
            r = g.sort_values("exact_orbit_payload_kg").iloc[(len(g) - 1) // 2]
            record = read_run(run_dir(root, t0, r["seed"]))
            folder = run_tables(record, None)
            vehicles.setdefault(folder, load_vehicle(folder))
            result = evaluate(decision_of(record, r), record.scenario, vehicles[folder], trajectory=True, log_every=10)
            b = {"launch_time_s": t0, "seed": int(r["seed"]), "payload_kg": result.payload_kg,
                 "exact_orbit_payload_kg": result.exact_orbit_payload_kg, **(result.delta_v_budget or {})}
            tb = THESIS_BUDGET_MS.get(int(t0))
            if tb:
                b.update({f"thesis_{c}_ms": v for c, v in zip(THESIS_BUDGET_COLUMNS, tb)})
            budget_rows.append(b)
    budget = pd.DataFrame(budget_rows)
    budget.to_csv(out / "budget.csv", index=False)

    # node-change cost (Fig 8.26): payload at t0 = 0 minus at t0, per seed; against the satellite's propellant
    ref = seeds[seeds["launch_time_s"] == 0.0].set_index("seed")["exact_orbit_payload_kg"]
    cost = seeds.assign(cost_kg=[ref.get(s, math.nan) - p for s, p in zip(seeds["seed"], seeds["exact_orbit_payload_kg"])])
    sat = pd.DataFrame([satellite_node_change(t) for t in sorted(seeds["launch_time_s"].unique())])
    costs = cost.groupby("launch_time_s")["cost_kg"].agg(["median", "min", "max"]).reset_index()
    sat = sat.merge(costs.rename(columns={"median": "plane_cost_median_kg", "min": "plane_cost_min_kg",
                                          "max": "plane_cost_max_kg"}), on="launch_time_s", how="left")
    sat.to_csv(out / "node_change_cost.csv", index=False)

    # plots
    fig, ax = plt.subplots(figsize=(7, 4))
    for seed, g in seeds.groupby("seed"):
        ax.plot(g["launch_time_s"] / 3600, g["exact_orbit_payload_kg"], ".", alpha=0.6, label=f"seed {seed}")
    ok = table[np.isfinite(table["median_exact_orbit_payload_kg"])]
    lo = ok["median_exact_orbit_payload_kg"] - seeds.groupby("launch_time_s")["exact_orbit_payload_kg"].min().reindex(ok["launch_time_s"]).to_numpy()
    hi = seeds.groupby("launch_time_s")["exact_orbit_payload_kg"].max().reindex(ok["launch_time_s"]).to_numpy() - ok["median_exact_orbit_payload_kg"]
    ax.errorbar(ok["launch_time_s"] / 3600, ok["median_exact_orbit_payload_kg"], yerr=[lo, hi], fmt="o-", color="k",
                capsize=3, label="median (bars: seed range)")
    th = pd.Series(THESIS_PAYLOAD_KG).sort_index()
    ax.plot(th.index / 3600, th.values, "s--", color="tab:red", label="thesis Table 8.15")
    ax.set_xlabel("launch time [h]")
    ax.set_ylabel("payload to the exact orbit [kg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "payload_vs_launch_time.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for (t0, seed), g in curves.groupby(["launch_time_s", "seed"]):
        ax.plot(g["ascents_flown"], g["best_exact_orbit_payload_kg"], lw=0.8,
                color=plt.cm.coolwarm((t0 + 7200) / 14400), alpha=0.8)
    ax.set_xlabel("ascents flown (per launch time and seed)")
    ax.set_ylabel("best exact-orbit payload within tolerances [kg]")
    ax.set_title("convergence (colour: launch time, blue -2 h to red +2 h)", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "convergence.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    s = sat.sort_values("node_shift_deg")
    for col in [c for c in s.columns if c.startswith("satellite_propellant_isp")]:
        ax.plot(s["node_shift_deg"].abs(), s[col], "--", label=f"satellite, Isp {col.removeprefix('satellite_propellant_isp').removesuffix('_kg')} s")
    ax.errorbar(s["node_shift_deg"].abs(), s["plane_cost_median_kg"],
                yerr=[s["plane_cost_median_kg"] - s["plane_cost_min_kg"], s["plane_cost_max_kg"] - s["plane_cost_median_kg"]],
                fmt="o", color="k", capsize=3, label="space plane (median, seed range)")
    ax.set_xlabel("|node shift| [deg]")
    ax.set_ylabel("propellant [kg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "node_change_cost.png", dpi=110)
    plt.close(fig)

    (out / "report.md").write_text(_markdown(root, seeds, table, budget, sat, settings, wall_s))
    return {"seeds": seeds, "payload": table, "budget": budget, "node_change": sat, "convergence": curves}


def _markdown(root, seeds, table, budget, sat, settings, wall_s) -> str:
    lines = [f"# Launch-window campaign by continuation: `{root}`", "",
             "Made by `python -m nasp_drake.window` (nasp_drake/campaign/window.py describes the method). Payload to "
             "the exact orbit: the propellant left after the insertion onto the circular 120 km orbit (eq 8.2), less "
             "what a 450 s burn spends to turn the plane onto the target plane (eqs 8.9-8.10 for node and inclination "
             f"together). A selection is the feasible ascent (strict rule) with the most of it within "
             f"{settings.node_tolerance_deg:g} deg of the target node and {settings.inclination_tolerance_deg:g} deg of "
             "the target inclination"
             + (f", with its apogee at least {settings.apogee_guard_km:g} km above 120 km at the crossing"
                if settings.select_with_guard else "") + ". Thesis values: de Vries (2022) Table 8.15 (its own payload measure, with its "
             "along-velocity insertion and node errors of several degrees).", ""]
    if wall_s is not None:
        lines += [f"Wall time of the campaign: {wall_s / 60:.1f} min.", ""]
    seed_list = sorted(seeds["seed"].unique())
    lines += ["## Payload per launch time (thesis Table 8.15)", "",
              "| launch time [s] | " + " | ".join(f"seed {s} [kg]" for s in seed_list)
              + " | median [kg] | spread [kg] | agree (max(150 kg, 3 %)) | median, thesis insertion [kg] | thesis [kg] | median - thesis [kg] | ascents per seed |",
              "|---|" + "---|" * len(seed_list) + "---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        per = seeds[seeds["launch_time_s"] == r["launch_time_s"]].set_index("seed")["exact_orbit_payload_kg"]
        lines.append(f"| {r['launch_time_s']:+g} | " + " | ".join(_fmt(per.get(s)) for s in seed_list)
                     + f" | {_fmt(r['median_exact_orbit_payload_kg'])} | {_fmt(r['seed_spread_kg'])} | "
                     f"{'yes' if r['seeds_agree'] else 'no'} | {_fmt(r['median_payload_thesis_insertion_kg'])} | "
                     f"{_fmt(r['thesis_payload_kg'])} | {_fmt(r['median_minus_thesis_kg'])} | {_fmt(r['median_ascents_flown'])} |")
    bad = monotone_violations(table)
    lines += ["", "Median payload against |t0|: " + ("it does not increase by more than the seeds' spread on either side."
                                                     if not bad else "it increases on " + "; ".join(bad) + "."), ""]
    lines += ["## The selections", "",
              "The last column is the thesis's own selection (8.3.3) for the like-for-like comparison: the knee of the "
              "run's MOEA/D front among its members with f2 <= 0.02, its payload and node error.", "",
              "| launch time [s] | seed | payload [kg] | exact orbit [kg] | thesis insertion [kg] | node error [deg] | "
              "inclination error [deg] | perigee [km] | apogee margin [km] | found in | ascents flown | "
              "thesis knee, f2 <= 0.02 [kg] (node [deg]) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in seeds.iterrows():
        lines.append(f"| {r['launch_time_s']:+g} | {int(r['seed'])} | {_fmt(r['payload_kg'])} | {_fmt(r['exact_orbit_payload_kg'])} | "
                     f"{_fmt(r['payload_thesis_insertion_kg'])} | {_fmt(r['node_error_deg'], 3)} | "
                     f"{_fmt(r['inclination_error_deg'], 3)} | {_fmt(r['perigee_km'], 1)} | {_fmt(r['apogee_margin_km'], 1)} | "
                     f"{r['found_in'] or '-'} | {int(r['ascents_flown'])} | "
                     + (f"{_fmt(r['thesis_knee_payload_kg'])} ({_fmt(r['thesis_knee_node_error_deg'], 2)}) |"
                        if math.isfinite(r.get("thesis_knee_payload_kg", math.nan)) else "none |"))
    lines += ["", "Each selection flies again with the command in `seeds.csv` (column `simulate_command`).", ""]
    if not budget.empty:
        cols = [("ideal", "ideal"), ("circularisation", "circ."), ("drag", "drag"), ("gravity", "gravity"),
                ("thrust", "thrust (eq 8.5)"), ("initial", "initial"), ("total", "total")]
        lines += ["## Delta-V budget of the selections (thesis Table 8.16; the seed with the median payload)", "",
                  "Ours [m/s], the thesis's in brackets.", "",
                  "| launch time [s] | seed | " + " | ".join(c[1] for c in cols) + " |", "|---|---|" + "---|" * len(cols)]
        keys = {"ideal": "dv_ideal_ms", "circularisation": "dv_circularisation_ms", "drag": "dv_drag_ms",
                "gravity": "dv_gravity_ms", "thrust": "dv_thrust_loss_printed_ms", "initial": "dv_initial_ground_ms",
                "total": "dv_total_ground_ms"}
        for _, r in budget.iterrows():
            cells = []
            for c, _label in cols:
                ours = r.get(keys[c], math.nan)
                th = r.get(f"thesis_{c}_ms", math.nan)
                cells.append(f"{_fmt(ours)} ({_fmt(th)})" if isinstance(th, float) and math.isfinite(th) else _fmt(ours))
            lines.append(f"| {r['launch_time_s']:+g} | {int(r['seed'])} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += ["## Node change: space plane against satellite (thesis Fig 8.26)", "",
              "| launch time [s] | node shift [deg] | satellite delta-V [m/s] | space plane's cost, median (min-max) [kg] |",
              "|---|---|---|---|"]
    for _, r in sat.sort_values("launch_time_s").iterrows():
        lines.append(f"| {r['launch_time_s']:+g} | {r['node_shift_deg']:.2f} | {r['satellite_delta_v_ms']:,.0f} | "
                     f"{_fmt(r['plane_cost_median_kg'])} ({_fmt(r['plane_cost_min_kg'])}-{_fmt(r['plane_cost_max_kg'])}) |")
    lines += ["", "Plots: `payload_vs_launch_time.png`, `convergence.png`, `node_change_cost.png`.", ""]
    return "\n".join(lines)
