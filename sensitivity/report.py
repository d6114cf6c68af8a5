"""Thesis chapter 9.2 on a campaign's selections, and what the thesis could not do.

    python -m sensitivity.report                                   # results/launch_window, t0 = 0 and -3600 s
    python -m sensitivity.report --campaign results/launch_window --launch-time 0 -3600 \
        --control-law robust thesis --draws 200 --seed 1 --workers 2 --out results/sensitivity

For each launch time it reads the campaign's selected decision vector (``report/selected_t0_<t0>s.json``) and
the run it came from (``runs/t0_<t0>s/seed_*``, whose settings every ascent here is flown with), then

1. flies the one-at-a-time perturbations of thesis section 9.2 (Figs 9.17-9.29, levels in
   :data:`THESIS_FIGURES`) with each ``--control-law``, and the other decision parameters the thesis left
   out (section 9.2.3);
2. gives the local derivatives of payload, node error, inclination error and apogee margin to every decision
   parameter (central differences, steps in :data:`FD_STEPS`);
3. flies a Monte Carlo of the selection under the joint dispersions of :data:`DISPERSIONS` and counts the
   draws that reach the target orbit (:func:`reached_orbit`), with the 95 % Wilson interval;
4. searches the run's feasible points that trade payload against margin (:func:`nondominated`), in decreasing
   payload, for the first whose Monte-Carlo probability of reaching the target orbit is at least
   ``--min-probability`` with a lower Wilson bound of at least ``--min-wilson-low`` over ``--draws`` draws
   (:func:`robust_search`; the same draws for every candidate);
5. refines the selection for robustness with the campaign's local search under margins for what the
   dispersions take (:func:`robust_refinement`), and reports the accepted point with the most payload.

Every ascent goes through sensitivity.sweep's ``run_case`` and its result store (``OUT/runs/results.jsonl``,
reused by full-case hash), on local processes or a Dask cluster. Writes ``one_at_a_time.csv``,
``finite_differences.csv``, ``monte_carlo.csv``, ``monte_carlo_draws.csv``, ``robust_candidates.csv``,
``report.md``, ``study.json`` and the plots into ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from . import catalogue
from .sweep import CURVES, _raise_interrupt, run_cases, sample, wilson_interval

# ------------------------------------------------------------------ the thesis's one-at-a-time study (9.2)


@dataclass(frozen=True)
class ThesisFigure:
    figure: str  # thesis figure (or section where the thesis shows no figure)
    param: str  # catalogue perturbation
    levels: tuple  # in the perturbation's unit
    levels_source: str  # where the levels come from
    finding: str  # what the thesis found (section 9.2)


_UNPRINTED = "levels not printed in the text (the figure's legend); the catalogue's defaults"
#: the perturbations of thesis section 9.2 and their levels, by figure (the thesis's own selections at
#: t0 = 0 and -3600 s; its findings paraphrased from sections 9.2.1-9.2.3)
THESIS_FIGURES = (
    ThesisFigure("9.17", "initial_speed", (-10.0, -5.0, 5.0, 10.0), "percent of 170 m/s; -10 % (-17 m/s) named in 9.2.1",
                 "most reach 120 km or just miss it; -10 % (-17 m/s) does not make enough lift to climb"),
    ThesisFigure("9.18", "flight_path_angle", (-1.0, -0.5, 0.5, 1.0), "a fixed offset (9.2.1); " + _UNPRINTED,
                 "the altitude history changes only slightly; the negative offsets at t0 = 0 stop just before the "
                 "pull-up (flight-path-angle oscillation)"),
    ThesisFigure("9.19", "heading", (-1.0, -0.5, 0.5, 1.0), "+-1 deg named in 9.2.1",
                 "+-1 deg makes a bank that loses altitude: terminated at once (take-off altitude 0 m)"),
    ThesisFigure("9.20", "mass", (-10.0, -5.0, -2.0, 2.0), _UNPRINTED,
                 "t0 = 0: one run terminated near the pull-up (oscillation), most others miss 120 km; t0 = -3600: "
                 "the negative variations still reach it"),
    ThesisFigure("9.21", "altitude", (100.0, 500.0, 1000.0), "1 km named in 9.2.1; " + _UNPRINTED,
                 "almost no difference but at +1 km: the 25 deg reference flight-path angle cannot be followed "
                 "(Fig 9.22), it oscillates and misses 120 km"),
    ThesisFigure("9.2.1 (no figure)", "angle_of_attack", (-1.0, -0.5, 0.5, 1.0), _UNPRINTED,
                 "no new information; some runs miss 120 km and descend"),
    ThesisFigure("9.2.1 (no figure)", "sideslip", (-1.0, -0.5, 0.5, 1.0), _UNPRINTED,
                 "no new information; some runs miss 120 km and descend"),
    ThesisFigure("9.2.1 (no figure)", "bank", (-1.0, -0.5, 0.5, 1.0), _UNPRINTED,
                 "no new information; some runs miss 120 km and descend"),
    ThesisFigure("9.23", "elevon_left_bias", (-0.5, -0.1, 0.1, 0.5), "0.1 deg named in 9.2.2; " + _UNPRINTED,
                 "several runs terminated at the pull-up (angle-of-attack bound); +0.1 deg misses 120 km"),
    ThesisFigure("9.24", "elevon_right_bias", (-0.5, -0.1, 0.1, 0.5), "as Fig 9.23",
                 "the same issues as the left elevon (Fig 9.23)"),
    ThesisFigure("9.25", "rudder_bias", (-0.5, -0.1, 0.1, 0.5), "as Fig 9.23",
                 "runs stop near the pull-up, miss 120 km, or reach it"),
    ThesisFigure("9.26", "surfaces_bias", (-0.5, -0.1, 0.1, 0.5), "as Fig 9.23 (one offset on all three surfaces)",
                 "terminated by one of the issues of Figs 9.23-9.25"),
    ThesisFigure("9.27", "tvc_bias", (-0.5, -0.1, 0.1, 0.5), "the control surfaces' offsets (9.2.2)",
                 "negative offsets terminate near 45 km (flight-path oscillation) at both launch times; positive "
                 "ones do not"),
    ThesisFigure("9.28", "equivalence_ratio_bias", (-0.1, -0.05, 0.05, 0.1), "-0.1 named in 9.2.2; " + _UNPRINTED,
                 "-0.1 cannot hold the altitude profile (too little acceleration); the others terminate on "
                 "oscillation, reach or just miss 120 km"),
    ThesisFigure("9.29", "pull_up_altitude", (-0.1, -0.01, 0.01, 0.1), "+10 m and +100 m named in 9.2.3 (levels in km)",
                 "negative changes miss 120 km; t0 = 0: +10 m still reaches orbit, +100 m oscillates into termination; "
                 "t0 = -3600: +100 m still reaches orbit"),
)

#: one-at-a-time families beyond the thesis's: the model dispersions of the Monte Carlo it did not perturb
EXTRA_FAMILIES = (
    ThesisFigure("not in 9.2", "density", (-10.0, -5.0, -2.0, 2.0, 5.0, 10.0), "this study (the Monte Carlo's "
                 "density dispersion, 1 and 2 sigma and beyond)", "the thesis did not perturb the atmosphere"),
)

#: central-difference step of each decision parameter (the catalogue perturbation's unit): small against the
#: parameter's range (thesis Table 8.9), large against the round-off of an ascent's outcome
FD_STEPS = {"gamma_1": 0.01, "gamma_2": 0.01, "gamma_3": 0.01, "gamma_4": 0.001, "gamma_5": 0.001, "gamma_6": 0.001,
            "alpha_1": 0.01, "alpha_2": 0.01, "alpha_3": 0.01, "pull_up_altitude": 0.001, "cutoff_altitude": 0.01,
            "max_equivalence_ratio": 0.001, "delta_i0": 0.01, "steepness": 0.01, "x_half": 0.001}
#: the decision parameters the thesis did not perturb (9.2.3): one-at-a-time at 10 and 100 finite-difference steps
#: (for the pull-up altitude that is Fig 9.29's 10 and 100 m, flown there)
DECISION_OAT = {name: (-100 * h, -10 * h, 10 * h, 100 * h) for name, h in FD_STEPS.items() if name != "pull_up_altitude"}


# ------------------------------------------------------------------ the joint dispersions


@dataclass(frozen=True)
class Dispersion:
    param: str  # catalogue perturbation
    kind: str  # normal (mu, sigma) or uniform (low, high), in the perturbation's unit
    a: float
    b: float
    why: str


#: joint dispersions of the Monte Carlo (independent; normal, one sigma given). Aerodynamic coefficients, thrust
#: and specific impulse are not among them: the plant and the G&C's onboard model read the same fused tables
#: (one ``veh`` argument to the compiled loop), so a scale on them would be known to the controller exactly, no
#: uncertainty; a plant-only scale needs a second table bundle through the compiled loop and the Drake plant.
DISPERSIONS = (
    Dispersion("initial_speed", "normal", 0.0, 1.0, "1.7 m/s: a runway take-off speed held to a few m/s"),
    Dispersion("flight_path_angle", "normal", 0.0, 0.1, "rotation at take-off flown to a tenth of a degree"),
    Dispersion("heading", "normal", 0.0, 0.1, "runway alignment and inertial heading at release"),
    Dispersion("mass", "normal", 0.0, 0.5, "670 kg: propellant loading and boil-off before take-off"),
    Dispersion("angle_of_attack", "normal", 0.0, 0.1, "take-off attitude (air-data and inertial errors)"),
    Dispersion("sideslip", "normal", 0.0, 0.1, "crosswind at take-off"),
    Dispersion("bank", "normal", 0.0, 0.1, "take-off attitude"),
    Dispersion("density", "normal", 0.0, 5.0, "day-to-day departure of the atmosphere from US76 (a few % up to "
               "50 km, more above)"),
    Dispersion("elevon_left_bias", "normal", 0.0, 0.05, "rigging and position-sensor bias; 1 sigma half of "
               "Fig 9.23's 0.1 deg"),
    Dispersion("elevon_right_bias", "normal", 0.0, 0.05, "as the left elevon, independent of it"),
    Dispersion("rudder_bias", "normal", 0.0, 0.05, "as the elevons"),
    Dispersion("tvc_bias", "normal", 0.0, 0.05, "thrust-vector alignment (Fig 9.27's offsets, 1 sigma 0.05 deg)"),
    Dispersion("equivalence_ratio_bias", "normal", 0.0, 0.01, "fuel-flow metering, 1 % of the equivalence ratio"),
)


def dispersion_samples(draws: int, seed: int, dispersions=DISPERSIONS) -> pd.DataFrame:
    """The Monte Carlo's levels (draws x perturbations), the same for every selection with the same seed (common
    random numbers); each column checked against its perturbation's accepted range."""
    dists = [(d.param, d.kind, d.a, d.b) for d in dispersions]
    u = np.random.default_rng(seed).random((draws, len(dists)))
    table = pd.DataFrame(sample(dists, u), columns=[d.param for d in dispersions])
    for d in dispersions:
        catalogue.get(d.param).check(float(table[d.param].min()))
        catalogue.get(d.param).check(float(table[d.param].max()))
    return table


# ------------------------------------------------------------------ outcome and selection rules


def reached_orbit(row, node_tolerance_deg=0.25, inclination_tolerance_deg=0.1) -> bool:
    """The target orbit: 120 km reached, not failed by the strict rule (Table 8.6 limits, gnc.objectives), and the
    orbit's node and inclination within the campaign report's tolerances of the target's."""
    return bool(row["termination_reason"] == "target_altitude_reached" and not bool(row["failed"])
                and abs(float(row["node_error_deg"])) <= node_tolerance_deg
                and abs(float(row["inclination_error_deg"])) <= inclination_tolerance_deg)


def passes(reached: int, draws: int, min_probability=0.99, min_wilson_low=0.95) -> bool:
    """The robust criterion: estimated probability >= min_probability and lower 95 % Wilson bound >= min_wilson_low."""
    return draws > 0 and reached / draws >= min_probability and wilson_interval(reached, draws)[0] >= min_wilson_low


def screen_allowance(screen_draws: int, min_probability=0.99) -> int:
    """Misses a candidate may have in the screening draws and still be confirmed: the expected misses of a
    candidate exactly at ``min_probability``, rounded down, plus one (one at 0.99 and 50 draws passes with 91 %)."""
    return int(math.floor((1.0 - min_probability) * screen_draws + 1e-9)) + 1


def robust_search(n_candidates: int, count_reached, screen_draws: int, draws: int, min_probability=0.99,
                  min_wilson_low=0.95, batch=4):
    """The first candidate (in the given order: decreasing payload) that passes :func:`passes` over ``draws``.

    ``count_reached(indices, n)`` flies the first ``n`` draws of each candidate index and returns the number
    that reached the target orbit, per index. Candidates are screened ``batch`` at a time on ``screen_draws``
    draws (a candidate with more misses than :func:`screen_allowance` is dropped); the first survivor in order
    is confirmed on all ``draws`` (its screening draws are among them). Returns (chosen index or None, log rows).
    """
    allowance = screen_allowance(screen_draws, min_probability)
    log = []
    for start in range(0, n_candidates, batch):
        chunk = list(range(start, min(start + batch, n_candidates)))
        screened = count_reached(chunk, screen_draws)
        for i, ok in zip(chunk, screened):
            row = {"candidate": i, "screen_draws": screen_draws, "screen_reached": int(ok),
                   "screen_passed": screen_draws - ok <= allowance}
            if row["screen_passed"]:
                reached = int(count_reached([i], draws)[0])
                low, high = wilson_interval(reached, draws)
                row.update(draws=draws, reached=reached, probability=reached / draws, wilson_low=low, wilson_high=high,
                           accepted=passes(reached, draws, min_probability, min_wilson_low))
                log.append(row)
                if row["accepted"]:
                    return i, log
            else:
                log.append(row)
    return None, log


# ------------------------------------------------------------------ robust refinement: dispersion margins on the
# smooth problem (nasp_drake.campaign.local)

#: the quantile of a Monte Carlo's losses that the margins cover (between the worst and the second-worst of 200
#: draws: a robust point may miss 1 % of the draws), and the safety factor laid on it
MARGIN_QUANTILE = 0.995
MARGIN_FACTOR = 1.1


@dataclass(frozen=True)
class Losses:
    """What the dispersions take from a point: its apogee margin [km], and how far they move its node and
    inclination errors [deg] (the MARGIN_QUANTILE quantile over the draws)."""

    apogee_km: float
    node_deg: float
    inclination_deg: float

    def max(self, other: "Losses") -> "Losses":
        return Losses(max(self.apogee_km, other.apogee_km), max(self.node_deg, other.node_deg),
                      max(self.inclination_deg, other.inclination_deg))


def dispersion_losses(nominal: dict, draws: pd.DataFrame) -> Losses:
    """The losses of one point from its unperturbed outcome ``nominal`` (apogee_margin_m, node_error_deg,
    inclination_error_deg) and its Monte-Carlo draws: apogee over every draw (a draw that fails early has the
    apogee margin its state had: a miss), node and inclination over the draws that reached 120 km unfailed."""
    q = lambda s: float(np.nanquantile(s, MARGIN_QUANTILE)) if np.isfinite(s).any() else 0.0  # noqa: E731
    apogee = (float(nominal["apogee_margin_m"]) - draws["apogee_margin_m"].to_numpy(dtype=float)) / 1e3
    ok = draws["reached_target_altitude"].astype(bool) & ~draws["failed"].astype(bool)
    node = np.abs(draws.loc[ok, "node_error_deg"].to_numpy(dtype=float) - float(nominal["node_error_deg"]))
    incl = np.abs(draws.loc[ok, "inclination_error_deg"].to_numpy(dtype=float) - float(nominal["inclination_error_deg"]))
    return Losses(max(0.0, q(apogee)), q(node) if len(node) else 0.0, q(incl) if len(incl) else 0.0)


def refined_target(losses: Losses, tol, lateral: bool):
    """The local search's constraints that leave room for ``losses``: apogee guard MARGIN_FACTOR x the apogee loss
    (+1 km, at most 100 km), node and inclination tolerances narrowed by MARGIN_FACTOR x their losses (to no less
    than a fifth of the tolerance)."""
    from nasp_drake.campaign.local import SmoothTarget
    return SmoothTarget(node_tolerance_deg=max(0.2 * tol[0], tol[0] - MARGIN_FACTOR * losses.node_deg),
                        inclination_tolerance_deg=max(0.2 * tol[1], tol[1] - MARGIN_FACTOR * losses.inclination_deg),
                        apogee_guard_km=min(100.0, 1.0 + MARGIN_FACTOR * losses.apogee_km), lateral=lateral)


def robust_refinement(losses: Losses, tol, lateral: bool, search, monte_carlo, rounds: int, screen_draws: int,
                      draws: int, min_probability=0.99, min_wilson_low=0.95):
    """Robust refinement by margins: round k maximises the exact-orbit payload under :func:`refined_target` of the
    losses known so far (``search(target, k)`` -> (decision or None, its unperturbed outcome dict, info dict)),
    screens the result on ``screen_draws`` draws and confirms it on ``draws`` as :func:`robust_search` does
    (``monte_carlo(decision, n)`` -> the first n draws' outcomes); a point that does not pass adds its own losses
    to the next round's. Returns (round accepted or None, its decision, log rows)."""
    allowance = screen_allowance(screen_draws, min_probability)
    log = []
    for k in range(rounds):
        target = refined_target(losses, tol, lateral)
        decision, nominal, info = search(target, k)
        row = {"round": k, "apogee_guard_km": target.apogee_guard_km, "node_tolerance_deg": target.node_tolerance_deg,
               "inclination_tolerance_deg": target.inclination_tolerance_deg, **info}
        if decision is None:
            log.append({**row, "screen_passed": False})
            break
        d = monte_carlo(decision, screen_draws)
        ok = int(d["reached_orbit"].sum())
        row.update(screen_draws=screen_draws, screen_reached=ok, screen_passed=screen_draws - ok <= allowance,
                   screen_missed_120km=int((~d["reached_target_altitude"].astype(bool)).sum()))
        if row["screen_passed"]:
            d = monte_carlo(decision, draws)
            reached = int(d["reached_orbit"].sum())
            low, high = wilson_interval(reached, draws)
            row.update(draws=draws, reached=reached, probability=reached / draws, wilson_low=low, wilson_high=high,
                       accepted=passes(reached, draws, min_probability, min_wilson_low))
            if row["accepted"]:
                log.append(row)
                return k, decision, log
        log.append(row)
        losses = losses.max(dispersion_losses(nominal, d))
    return None, None, log


# ------------------------------------------------------------------ the campaign's selections


@dataclass
class Selection:
    launch_time_s: float
    decision: object  # gnc.decision.Decision
    run_dir: Path
    scenario: object  # the run's AscentScenario
    tables: str


def _t0_name(t0: float) -> str:
    return f"t0_{t0:g}s"


def available_launch_times(campaign: Path) -> list:
    out = []
    for f in sorted((campaign / "report").glob("selected_t0_*s.json")):
        try:
            out.append(float(f.name[len("selected_t0_"):-len("s.json")]))
        except ValueError:
            continue
    return sorted(out)


def load_selection(campaign: Path, t0: float) -> Selection:
    """The campaign's selected decision vector at ``t0`` and the run it came from (selected.csv's run_dir)."""
    from nasp_drake.campaign.runs import read_run, run_tables
    from nasp_drake.gnc.decision import Decision

    decision = Decision(**json.loads((campaign / "report" / f"selected_{_t0_name(t0)}.json").read_text()))
    run_dir = None
    selected = campaign / "report" / "selected.csv"
    if selected.is_file():
        table = pd.read_csv(selected)
        match = table[np.isclose(table["launch_time_s"], t0)]
        if len(match) and "run_dir" in match:
            run_dir = campaign / "runs" / _t0_name(t0) / Path(str(match["run_dir"].iloc[0])).name
        elif len(match) and "seed" in match:  # a launch-window campaign's report (python -m nasp_drake.window)
            run_dir = campaign / "runs" / _t0_name(t0) / f"seed_{int(match['seed'].iloc[0])}"
    if run_dir is None or not run_dir.is_dir():
        seeds = sorted((campaign / "runs" / _t0_name(t0)).glob("seed_*"))
        if len(seeds) != 1:
            raise ValueError(f"{campaign}: cannot tell which run of {_t0_name(t0)} the selection came from "
                             f"(report/selected.csv names none, {len(seeds)} seed folders)")
        run_dir = seeds[0]
    record = read_run(run_dir)
    return Selection(float(t0), decision, run_dir, record.scenario, run_tables(record))


def nondominated(payload, apogee_margin, node_room) -> np.ndarray:
    """Mask of the points no other point beats in all three of payload, apogee margin and node room (tolerance
    minus |node error|) while being better in one: the candidates a robust search needs, one per trade of
    payload against margin (the points right behind the best payload are near-copies of it, on the same edge)."""
    P, A, N = (np.asarray(v, dtype=float) for v in (payload, apogee_margin, node_room))
    keep = np.ones(len(P), bool)
    for i in range(len(P)):
        dominated = (P >= P[i]) & (A >= A[i]) & (N >= N[i]) & ((P > P[i]) | (A > A[i]) | (N > N[i]))
        keep[i] = not dominated.any()
    return keep


def feasible_candidates(sel: Selection, node_tolerance_deg: float, inclination_tolerance_deg: float,
                        limit: int, front_only: bool = True) -> pd.DataFrame:
    """The run's feasible points (front, refinement, generations) within the tolerances, one row per distinct
    decision vector, in decreasing payload; with ``front_only`` only those :func:`nondominated` in payload, apogee
    margin and node room. The selection itself is among them.

    Where more than ``limit`` points qualify, the ``limit - limit // 2`` of most payload are kept and the other
    ``limit // 2`` are spread evenly over the apogee-margin ranks of the rest, its largest margin included: a run
    whose local searches crowd one family near its optimum (hundreds of points within 100 kg, a few km of margin)
    would otherwise fill the list with that family alone, and the points with tens of km of margin would never be
    screened (results/sensitivity/README.md says which points survived)."""
    from nasp_drake.gnc.decision import Decision
    names = [f.name for f in dataclasses.fields(Decision) if f.name != "lateral"]
    from nasp_drake.campaign.window import REFINE_STAGES
    # refine_*.csv.gz: the committed copies of a launch-window campaign's local searches (results/launch_window)
    files = [sel.run_dir / n for n in ("front.csv", "front_global.csv", *(f"refine_{s}.csv" for s in REFINE_STAGES),
                                       *(f"refine_{s}.csv.gz" for s in REFINE_STAGES if s != "sobol"))]
    files += sorted((sel.run_dir / "generations").glob("*.csv"))
    frames = []
    for f in files:
        if f.is_file():
            t = pd.read_csv(f)
            if set(names + ["payload_kg", "failed", "node_error_deg", "inclination_error_deg"]) <= set(t.columns):
                frames.append(t.assign(source=f.relative_to(sel.run_dir).as_posix()))
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=names + ["payload_kg"])
    ok = ((table["termination_reason"] == "target_altitude_reached") & ~table["failed"].astype(bool)
          & (table["node_error_deg"].abs() <= node_tolerance_deg)
          & (table["inclination_error_deg"].abs() <= inclination_tolerance_deg))
    table = table[ok].drop_duplicates(subset=names).sort_values("payload_kg", ascending=False, kind="stable")
    if front_only and len(table):
        apogee = table["apogee_margin_m"] if "apogee_margin_m" in table else np.zeros(len(table))
        table = table[nondominated(table["payload_kg"], apogee,
                                   node_tolerance_deg - table["node_error_deg"].abs())]
    rows = []
    for _, r in table.iterrows():
        try:
            Decision(**{n: float(r[n]) for n in names}, lateral=sel.decision.lateral)
        except ValueError:
            continue
        rows.append(r)
    chosen = pd.DataFrame(rows).reset_index(drop=True)
    if len(chosen) <= limit:
        return chosen
    top = limit - limit // 2
    if limit // 2 == 0 or "apogee_margin_m" not in chosen:
        return chosen.iloc[:limit].reset_index(drop=True)
    rest = chosen.iloc[top:].sort_values("apogee_margin_m", kind="stable")
    picks = np.unique(np.round(np.linspace(0, len(rest) - 1, limit // 2)).astype(int))
    spread = rest.iloc[picks]
    return (pd.concat([chosen.iloc[:top], spread]).sort_values("payload_kg", ascending=False, kind="stable")
            .reset_index(drop=True))


# ------------------------------------------------------------------ cases


def _scenario(sel: Selection, law: str):
    return dataclasses.replace(sel.scenario, settings=dataclasses.replace(sel.scenario.settings, control_law=law))


def _base(sel: Selection, law: str, decision=None, trajectory=False) -> dict:
    scenario = _scenario(sel, law)
    decision = sel.decision if decision is None else decision
    return {"decision": dataclasses.asdict(decision), "launch_time_s": sel.launch_time_s, "tables": sel.tables,
            "failure_rule": scenario.failure_rule, "duration_s": scenario.duration_s,
            "scenario": scenario.to_record(), "trajectory": trajectory, "log_every": 20}


def _outcome(row, tol) -> dict:
    return {"termination_reason": row["termination_reason"], "failed": bool(row["failed"]),
            "failure_reason": row["failure_reason"], "reached_target_altitude": bool(row["reached_target"]),
            "reached_orbit": reached_orbit(row, *tol), "payload_kg": float(row["payload_kg"]),
            "node_error_deg": float(row["node_error_deg"]), "inclination_error_deg": float(row["inclination_error_deg"]),
            "apogee_margin_m": float(row["apogee_margin_m"]), "final_altitude_m": float(row["final_altitude_m"]),
            "time_s": float(row["time_s"]), "max_dynamic_pressure_pa": float(row["max_dynamic_pressure_pa"])}


class Study:
    """Runs cases through sensitivity.sweep.run_cases into one result store; keeps the rows by case index."""

    def __init__(self, out: Path, executor, quiet: bool):
        self.store = out / "runs"
        self.store.mkdir(parents=True, exist_ok=True)
        self.executor, self.quiet = executor, quiet
        self.errors = {}

    def run(self, cases: list) -> dict:
        for i, c in enumerate(cases):
            c["index"] = i
        rows, errors = run_cases(cases, self.store, self.executor, quiet=self.quiet)
        for i, message in errors.items():
            self.errors[f"{cases[i]['launch_time_s']:g}/{cases[i]['levels']}"] = message
        return {r["index"]: r for r in rows}


def one_at_a_time(study: Study, selections, laws, tol):
    families = [(f.figure, f.param, f.levels) for f in THESIS_FIGURES + EXTRA_FAMILIES]
    families += [("9.2.3 (not done)", name, levels) for name, levels in DECISION_OAT.items()]
    cases, meta = [], []
    for sel in selections:
        for law in laws:
            base = _base(sel, law, trajectory=True)
            cases.append({**base, "levels": {}})
            meta.append((sel.launch_time_s, law, "figure", "none", 0.0))
            for figure, param, levels in families:
                for v in levels:
                    catalogue.get(param).check(v)
                    cases.append({**base, "levels": {param: float(v)}})
                    meta.append((sel.launch_time_s, law, figure, param, float(v)))
    rows = study.run(cases)
    table, curves = [], {}
    for i, (t0, law, figure, param, level) in enumerate(meta):
        if i not in rows:
            continue
        r = rows[i]
        table.append({"launch_time_s": t0, "control_law": law, "figure": figure, "param": param, "level": level,
                      "unit": catalogue.get(param).unit if param != "none" else "", **_outcome(r, tol)})
        curves[(t0, law, param, level)] = {k: r.get(k) for k in CURVES}
    return pd.DataFrame(table), curves


def central_difference(lo: dict | None, hi: dict | None, h: float) -> dict:
    """(f(x + h) - f(x - h)) / 2h of payload, node, inclination and apogee margin; NaN unless both sides reach
    120 km without failing (across a termination the outcome jumps and has no derivative)."""
    both = lo is not None and hi is not None and all(
        r["termination_reason"] == "target_altitude_reached" and not r["failed"] for r in (lo, hi))
    return {key: (hi[key] - lo[key]) / (2 * h) if both else float("nan")
            for key in ("payload_kg", "node_error_deg", "inclination_error_deg", "apogee_margin_m")}


def finite_differences(study: Study, selections, tol):
    """Central differences at each FD_STEPS step h and at 10 h (the two agree where the outcome is smooth)."""
    cases, meta = [], []
    for sel in selections:
        base = _base(sel, sel.scenario.settings.control_law)
        for name, h in FD_STEPS.items():
            for scale in (1.0, 10.0):
                for sign in (-1.0, 1.0):
                    cases.append({**base, "levels": {name: sign * scale * h}})
                    meta.append((sel.launch_time_s, name, scale, sign))
    rows = study.run(cases)
    index = {m: i for i, m in enumerate(meta)}
    out = []
    for sel in selections:
        for name, h in FD_STEPS.items():
            row = {"launch_time_s": sel.launch_time_s, "param": name, "unit": catalogue.get(name).unit, "step": h}
            for scale, suffix in ((1.0, ""), (10.0, "_10h")):
                lo = rows.get(index[(sel.launch_time_s, name, scale, -1.0)])
                hi = rows.get(index[(sel.launch_time_s, name, scale, 1.0)])
                row.update({f"d_{k}{suffix}": v for k, v in central_difference(lo, hi, scale * h).items()})
                row[f"minus_side{suffix}"] = lo["termination_reason"] if lo else "error"
                row[f"plus_side{suffix}"] = hi["termination_reason"] if hi else "error"
            out.append(row)
    return pd.DataFrame(out)


def monte_carlo_cases(sel: Selection, law: str, samples: pd.DataFrame, n: int, decision=None) -> list:
    base = _base(sel, law, decision=decision)
    return [{**base, "levels": {k: float(v) for k, v in samples.iloc[j].items()}} for j in range(n)]


def mc_rows(study: Study, sel, law, samples, n, decision, tol, label) -> pd.DataFrame:
    rows = study.run(monte_carlo_cases(sel, law, samples, n, decision))
    out = []
    for j in range(n):
        if j in rows:
            out.append({"launch_time_s": sel.launch_time_s, "selection": label, "control_law": law, "draw": j,
                        **{f"level_{k}": float(v) for k, v in samples.iloc[j].items()}, **_outcome(rows[j], tol)})
    return pd.DataFrame(out)


def mc_summary(draws: pd.DataFrame, nominal_payload: float) -> dict:
    n = len(draws)
    reached = int(draws["reached_orbit"].sum())
    low, high = wilson_interval(reached, n)
    good = draws[draws["reached_orbit"]]
    q = lambda s, p: float(np.percentile(s, p)) if len(s) else float("nan")  # noqa: E731
    return {"draws": n, "reached": reached, "probability": reached / n if n else float("nan"), "wilson_low": low,
            "wilson_high": high, "payload_p05_kg": q(draws["payload_kg"], 5), "payload_p50_kg": q(draws["payload_kg"], 50),
            "nominal_payload_kg": nominal_payload,
            "reached_120km": int(draws["reached_target_altitude"].sum()), "failed": int(draws["failed"].sum()),
            "missed_or_failed": int((~draws["reached_target_altitude"] | draws["failed"]).sum()),
            "node_out_of_tolerance": int((draws["reached_target_altitude"] & ~draws["failed"] & ~draws["reached_orbit"]).sum()),
            "payload_p05_reached_kg": q(good["payload_kg"], 5), "payload_p50_reached_kg": q(good["payload_kg"], 50),
            "node_error_p05_deg": q(draws["node_error_deg"], 5), "node_error_p50_deg": q(draws["node_error_deg"], 50),
            "node_error_p95_deg": q(draws["node_error_deg"], 95)}


def _refine_robust(study: Study, sel: Selection, law: str, samples: pd.DataFrame, tol, args, nominal, nominal_draws):
    """:func:`robust_refinement` for one selection: the run's problem (its run.json), the local search
    (SLSQP then compass) in the run's box joined with thesis Tables 8.13-8.14, each round started from the last
    round's point, ``args.robust_budget`` ascents per round. Returns (round, decision, log rows, flown table)."""
    from nasp_drake.campaign.local import local_search
    from nasp_drake.campaign.refine import local_box, problem_from_record
    from nasp_drake.gnc.decision import Decision

    problem = problem_from_record(sel.run_dir / "run.json")
    lower, upper = local_box(problem)
    names = list(problem.names)
    state = {"x": np.array([getattr(sel.decision, n) for n in names], dtype=float)}
    tables = []

    def search(target, k):
        r = local_search(problem, state["x"], lower, upper, method="slsqp+compass", budget=args.robust_budget,
                         target=target, seed=args.seed + k)
        tables.append(r.log.assign(robust_round=k, apogee_guard_km=target.apogee_guard_km,
                                   node_tolerance_deg=target.node_tolerance_deg,
                                   inclination_tolerance_deg=target.inclination_tolerance_deg))
        info = {"local_flown": r.flown, "local_wall_s": r.wall_s}
        if not r.met:
            return None, None, {**info, "note": "no flown point met the margins"}
        state["x"] = r.x
        row = r.log[(r.log[names].to_numpy(dtype=float) == r.x).all(axis=1)].iloc[0]
        info.update(payload_kg=float(row["payload_kg"]), exact_orbit_payload_kg=float(row["exact_orbit_payload_kg"]),
                    node_error_deg=float(row["node_error_deg"]), apogee_margin_m=float(row["apogee_margin_m"]))
        return Decision(**dict(zip(names, map(float, r.x))), lateral=problem.lateral), row.to_dict(), info

    def monte_carlo(decision, n):
        return mc_rows(study, sel, law, samples, n, decision, tol, "robust refinement")

    losses = dispersion_losses(nominal.to_dict(), nominal_draws)
    k, decision, log = robust_refinement(losses, tol, problem.lateral, search, monte_carlo, args.robust_rounds,
                                         args.screen_draws, args.draws, args.min_probability, args.min_wilson_low)
    return k, decision, log, (pd.concat(tables, ignore_index=True) if tables else pd.DataFrame())


# ------------------------------------------------------------------ writing


def _verdict(r, unit="") -> str:
    if r["reached_orbit"]:
        return f"orbit, {r['payload_kg']:,.0f} kg, node {r['node_error_deg']:+.2f} deg"
    if r["termination_reason"] == "target_altitude_reached" and not r["failed"]:
        return (f"120 km, {r['payload_kg']:,.0f} kg, but node {r['node_error_deg']:+.2f} / incl "
                f"{r['inclination_error_deg']:+.2f} deg out of tolerance")
    if r["termination_reason"] == "target_altitude_reached":
        return f"120 km, but failed ({r['failure_reason']})"
    if r["termination_reason"] in ("apogee_below_target", "time_limit") or r["failure_reason"] == "target_altitude_not_reached":
        return f"misses 120 km (apogee {r['apogee_margin_m'] / 1e3:+.1f} km)"
    return f"terminated at {r['time_s']:.0f} s, {r['final_altitude_m'] / 1e3:.1f} km ({r['termination_reason']})"


def _fmt_level(v, unit):
    u = {"percent": " %", "deg": " deg", "m": " m", "km": " km", "-": ""}.get(unit, f" {unit}")
    return f"{v:+g}{u}"


def plot_families(out: Path, oat: pd.DataFrame, curves: dict, t0s, laws):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = []
    for f in THESIS_FIGURES + EXTRA_FAMILIES:
        for what, key, ylabel in (("altitude", "altitude_m", "altitude [km]"),
                                  ("flight_path_angle", "flight_path_angle_deg", "flight-path angle [deg]")):
            if what == "flight_path_angle" and f.param != "altitude":
                continue  # the thesis shows the flight-path angle for the altitude family only (Fig 9.22)
            fig_no = "9.22" if what == "flight_path_angle" else f.figure
            fig, axes = plt.subplots(len(t0s), len(laws), figsize=(5.2 * len(laws), 3.2 * len(t0s)), squeeze=False,
                                     sharex=True)
            for a, t0 in enumerate(t0s):
                for b, law in enumerate(laws):
                    ax = axes[a][b]
                    for level in (0.0,) + tuple(f.levels):
                        c = curves.get((t0, law, "none", 0.0) if level == 0.0 else (t0, law, f.param, level))
                        if not c or c.get("t_s") is None:
                            continue
                        y = np.array(c[key]) / (1e3 if key == "altitude_m" else 1.0)
                        ax.plot(c["t_s"], y, lw=1.0 if level else 1.6, c="k" if level == 0.0 else None,
                                label="nominal" if level == 0.0 else _fmt_level(level, catalogue.get(f.param).unit))
                    if key == "altitude_m":
                        ax.axhline(120.0, c="0.5", ls=":", lw=0.8)
                    ax.set_title(f"t0 = {t0:g} s, {law} G&C", fontsize=9)
                    ax.set_ylabel(ylabel, fontsize=8)
                    ax.tick_params(labelsize=7)
                    if a == len(t0s) - 1:
                        ax.set_xlabel("time [s]", fontsize=8)
                    ax.legend(fontsize=6, loc="best")
            title = f"cf. thesis Fig {fig_no}" if fig_no[0].isdigit() else "not in the thesis"
            fig.suptitle(f"{title}: {catalogue.get(f.param).enters}", fontsize=10)
            fig.tight_layout()
            name = f"fig_{fig_no.split(' ')[0].replace('.', '_')}_{f.param}.png"
            if f.figure.startswith("9.2.1"):
                name = f"sec_9_2_1_{f.param}.png"
            elif not f.figure[0].isdigit():
                name = f"beyond_{f.param}.png"
            fig.savefig(out / name, dpi=72)
            plt.close(fig)
            names.append(name)
    return names


def plot_monte_carlo(out: Path, draws: pd.DataFrame, tol):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t0s = sorted(draws["launch_time_s"].unique(), reverse=True)
    fig, axes = plt.subplots(len(t0s), 2, figsize=(10, 3.2 * len(t0s)), squeeze=False)
    for a, t0 in enumerate(t0s):
        d = draws[draws["launch_time_s"] == t0]
        for label, g in d.groupby("selection"):
            axes[a][0].hist(g["payload_kg"], bins=30, alpha=0.6, label=label)
            axes[a][1].hist(g["node_error_deg"].clip(-1, 1), bins=40, alpha=0.6, label=label)
        axes[a][0].set(xlabel="payload [kg] (0: failed)", ylabel="draws", title=f"t0 = {t0:g} s")
        axes[a][1].set(xlabel="node error [deg] (clipped to +-1)", title=f"t0 = {t0:g} s")
        for x in (-tol[0], tol[0]):
            axes[a][1].axvline(x, c="k", ls="--", lw=0.8)
        axes[a][0].legend(fontsize=7)
        axes[a][1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "monte_carlo.png", dpi=72)
    plt.close(fig)


def write_report(out: Path, ctx: dict):
    oat, fd, mc, cands, sels, laws, tol = (ctx[k] for k in ("oat", "fd", "mc", "candidates", "selections", "laws", "tol"))
    L = ["# Sensitivity of the campaign's selections (thesis section 9.2, and beyond)", "",
         f"Made by `{ctx['command']}` at commit {ctx['commit']} on {ctx['date']} ({ctx['wall_s']:.0f} s wall time). "
         "How to read and rerun it: README.md beside this file.", "",
         f"**Target orbit** (every \"orbit\" below): 120 km reached, not failed by the strict rule (Table 8.6 limits), "
         f"node within {tol[0]:g} deg and inclination within {tol[1]:g} deg of the target (the campaign report's "
         "selection tolerances).", "", "## The selections, unperturbed", "",
         "| t0 [s] | G&C law | outcome |", "|---|---|---|"]
    for sel in sels:
        for law in laws:
            r = oat[(oat.launch_time_s == sel.launch_time_s) & (oat.control_law == law) & (oat.param == "none")]
            if len(r):
                L.append(f"| {sel.launch_time_s:g} | {law} | {_verdict(r.iloc[0])} (apogee margin "
                         f"{r.iloc[0]['apogee_margin_m'] / 1e3:+.1f} km) |")
    L += ["", "The selections were optimised with the robust G&C (docs/control_robustness.md); with the thesis's "
          "chapter 6 laws they are a different ascent, shown for comparison with the thesis's own study.", "",
          "## Thesis section 9.2 one at a time, beside ours (one_at_a_time.csv)", "",
          "Each cell lists the levels in order; the plots (fig_9_*.png) are the thesis figures' altitude-time "
          "histories.", "", "| Figure | perturbation (levels) | t0 [s] | thesis | ours, robust G&C | ours, thesis G&C |",
          "|---|---|---|---|---|---|"]
    for f in THESIS_FIGURES + EXTRA_FAMILIES:
        unit = catalogue.get(f.param).unit
        for sel in sels:
            cells = []
            for law in ("robust", "thesis"):
                sub = oat[(oat.launch_time_s == sel.launch_time_s) & (oat.control_law == law) & (oat.param == f.param)]
                cells.append("; ".join(f"{_fmt_level(r['level'], unit)}: {_verdict(r)}" for _, r in
                                       sub.sort_values("level").iterrows()) if len(sub) else "not flown")
            L.append(f"| {f.figure} | {f.param} ({', '.join(_fmt_level(v, unit) for v in f.levels)}) | "
                     f"{sel.launch_time_s:g} | {f.finding} | {cells[0]} | {cells[1]} |")
    extra = oat[oat.figure == "9.2.3 (not done)"]
    if len(extra):
        L += ["", "### The other decision parameters (thesis 9.2.3 stopped before them)", "",
              "Levels at 10 and 100 finite-difference steps (FD_STEPS); count of levels reaching the target orbit.", "",
              "| t0 [s] | G&C law | parameter | levels reaching orbit | failures |", "|---|---|---|---|---|"]
        for (t0, law, param), g in extra.groupby(["launch_time_s", "control_law", "param"], sort=False):
            bad = "; ".join(f"{_fmt_level(r['level'], r['unit'])}: {_verdict(r)}" for _, r in g.iterrows()
                            if not r["reached_orbit"])
            L.append(f"| {t0:g} | {law} | {param} | {int(g['reached_orbit'].sum())} / {len(g)} | {bad or '-'} |")
    L += ["", "## Local derivatives to every decision parameter (finite_differences.csv)", "",
          "Central differences (f(x + h) - f(x - h)) / 2h around each selection with the run's G&C, step h per "
          "parameter in its unit (FD_STEPS), and the same at 10 h: where the two disagree the outcome is not smooth "
          "at that scale (a switch of the guidance, the pull-up or the cut-off moving by one update). Blank where a "
          "side misses 120 km or fails (no derivative across a termination).", "",
          "| t0 [s] | parameter | h | d payload [kg/unit] (h; 10 h) | d node [deg/unit] (h; 10 h) | "
          "d inclination [deg/unit] | d apogee margin [km/unit] |", "|---|---|---|---|---|---|---|"]
    for _, r in fd.iterrows():
        def g(k, s=1.0):
            return "" if not np.isfinite(r[k]) else f"{r[k] * s:+.4g}"
        L.append(f"| {r['launch_time_s']:g} | {r['param']} [{r['unit']}] | {r['step']:g} | {g('d_payload_kg')}; "
                 f"{g('d_payload_kg_10h')} | {g('d_node_error_deg')}; {g('d_node_error_deg_10h')} | "
                 f"{g('d_inclination_error_deg')} | {g('d_apogee_margin_m', 1e-3)} |")
    L += ["", "## Monte Carlo under joint dispersions (monte_carlo.csv, monte_carlo_draws.csv)", "",
          f"{ctx['draws']} draws, seed {ctx['seed']}, the same draws for every selection (common random numbers). "
          "Independent normal dispersions, one sigma:", "", "| perturbation | sigma | why |", "|---|---|---|"]
    for d in DISPERSIONS:
        L.append(f"| {d.param} ({catalogue.get(d.param).enters}) | {d.b:g} {catalogue.get(d.param).unit} | {d.why} |")
    L += ["", "Not dispersed: aerodynamic coefficients, thrust and specific impulse. The plant and the G&C's onboard "
          "model read the same fused vehicle tables, so a scale on them would be known to the controller exactly "
          "(no uncertainty); a plant-only scale needs a second table bundle through the compiled loop and the "
          "Drake plant, not done here. The density scale acts on plant and G&C alike, as an air-data system "
          "measuring the actual dynamic pressure would. The take-off altitude (a runway's) is not dispersed.", "",
          "| t0 [s] | selection | draws | target orbit | probability | 95 % Wilson | missed 120 km or failed | "
          "node/incl out | payload p05 / p50 [kg] (0 = failed) | node error p05 / p50 / p95 [deg] |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in mc.iterrows():
        L.append(f"| {r['launch_time_s']:g} | {r['selection']} | {r['draws']} | {r['reached']} | {r['probability']:.3f} | "
                 f"[{r['wilson_low']:.3f}, {r['wilson_high']:.3f}] | {r['missed_or_failed']} "
                 f"| {r['node_out_of_tolerance']} | {r['payload_p05_kg']:,.0f} / {r['payload_p50_kg']:,.0f} | "
                 f"{r['node_error_p05_deg']:+.2f} / {r['node_error_p50_deg']:+.2f} / {r['node_error_p95_deg']:+.2f} |")
    L += ["", "## A robust selection (robust_candidates.csv)", "",
          "The run's feasible points within the tolerances that no other feasible point beats in payload, apogee "
          "margin and node room (tolerance minus |node error|) together, in decreasing payload (at most "
          f"{ctx['max_candidates']}: where more qualify, the {ctx['max_candidates'] - ctx['max_candidates'] // 2} of "
          f"most payload and {ctx['max_candidates'] // 2} spread evenly over the apogee margin of the rest), "
          f"screened {ctx['batch']} at a time on the first {ctx['screen_draws']} draws (a candidate with more than "
          f"{screen_allowance(ctx['screen_draws'], ctx['min_probability'])} misses is dropped); the first survivor is "
          f"flown on all {ctx['draws']} draws and accepted if its probability is >= {ctx['min_probability']:g} and "
          f"its lower Wilson bound >= {ctx['min_wilson_low']:g}.", "",
          f"Then the robust refinement (up to {ctx['robust_rounds']} rounds of {ctx['robust_budget']} ascents): the "
          "local search of the launch-window campaign (SLSQP then compass, most payload to the exact target orbit) "
          "from the selection, with margins for what the dispersions take: an apogee guard of "
          f"{MARGIN_FACTOR:g} x the apogee margin the Monte Carlo's draws lose (their {MARGIN_QUANTILE:g} quantile) "
          "+ 1 km, and the node and inclination tolerances narrowed by the same factor x how far the draws move "
          "them. Each round's point is screened and confirmed as above; one that fails adds its own losses to the "
          "next round's margins. The robust selection is the accepted point with the most payload.", "",
          "| t0 [s] | nominal payload [kg] | robust payload [kg] | cost of robustness [kg] | robust: probability "
          "[Wilson] | run's points screened | refinement rounds | robust decision |",
          "|---|---|---|---|---|---|---|---|"]
    for t0, info in ctx["robust"].items():
        rounds = info.get("refinement_rounds", 0)
        if info["chosen"] is None:
            L.append(f"| {t0:g} | {info['nominal_payload_kg']:,.0f} | none found | - | - | {info['screened']} | "
                     f"{rounds} | - |")
        else:
            L.append(f"| {t0:g} | {info['nominal_payload_kg']:,.0f} | {info['payload_kg']:,.0f} | "
                     f"{info['nominal_payload_kg'] - info['payload_kg']:,.0f} | {info['probability']:.3f} "
                     f"[{info['wilson_low']:.3f}, {info['wilson_high']:.3f}] | {info['screened']} | {rounds} | "
                     f"`robust_t0_{t0:g}s.json` ({info['source']}) |")
    rows = [r for r in ctx["candidates"] if r.get("source") == "robust refinement"]
    if rows:
        L += ["", "The refinement's rounds (robust_candidates.csv, source `robust refinement`; every ascent its local "
              "searches flew in robust_refinement_t0_<t0>s.csv.gz):", "",
              "| t0 [s] | round | apogee guard [km] | node / inclination tolerance [deg] | ascents | payload [kg] | "
              "apogee margin [km] | node [deg] | screening | confirmation [Wilson] | accepted |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            fin = lambda v: isinstance(v, (int, float)) and math.isfinite(v)  # noqa: E731
            conf = (f"{r['reached']}/{r['draws']} [{r['wilson_low']:.3f}, {r['wilson_high']:.3f}]"
                    if fin(r.get("draws")) else "-")
            L.append(f"| {r['launch_time_s']:g} | {r['round']} | {r['apogee_guard_km']:.1f} | "
                     f"{r['node_tolerance_deg']:.3f} / {r['inclination_tolerance_deg']:.3f} | {r.get('local_flown', '-')} | "
                     + (f"{r['payload_kg']:,.0f} | {r['apogee_margin_m'] / 1e3:.1f} | {r['node_error_deg']:+.3f} | "
                        if fin(r.get("payload_kg")) else f"{r.get('note', '-')} | - | - | ")
                     + (f"{r['screen_reached']}/{r['screen_draws']} | " if fin(r.get("screen_draws")) else "- | ")
                     + f"{conf} | {'yes' if r.get('accepted') else 'no'} |")
    L += ["", "The nominal payload is the selection's, unperturbed, with the true insertion; a robust payload is that "
          "of the chosen point unperturbed (its Monte-Carlo median is in the table above).", ""]
    if ctx["errors"]:
        L += ["## Runs that raised", ""] + [f"- {k}: {v}" for k, v in ctx["errors"].items()] + [""]
    (out / "report.md").write_text("\n".join(L) + "\n")


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).resolve().parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


# ------------------------------------------------------------------ command


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sensitivity.report", description=__doc__.split("\n\n")[0])
    parser.add_argument("--campaign", type=Path, default=Path("results/launch_window"),
                        help="campaign folder with report/selected_t0_*s.json and runs/ (default results/launch_window)")
    parser.add_argument("--launch-time", type=float, nargs="+", default=[0.0, -3600.0],
                        help="launch times t0 [s] with a selection in the campaign (default 0 -3600, thesis 9.2)")
    parser.add_argument("--control-law", nargs="+", choices=("robust", "thesis"), default=["robust", "thesis"],
                        help="G&C laws of the one-at-a-time study (default both); the rest flies the run's own")
    parser.add_argument("--draws", type=int, default=200, help="Monte-Carlo draws per selection (200-20000, default 200)")
    parser.add_argument("--screen-draws", type=int, default=50,
                        help="draws of the robust search's screening (10 to --draws, default 50)")
    parser.add_argument("--max-candidates", type=int, default=80,
                        help="feasible points the robust search tries at most per launch time, those no other "
                             "point beats in payload, apogee margin and node room together, in decreasing payload "
                             "(1-1000, default 80)")
    parser.add_argument("--robust-rounds", type=int, default=4,
                        help="rounds of the robust refinement (dispersion margins on the smooth problem, then a "
                             "Monte Carlo) per launch time (0-10, default 4; 0: only the run's own points)")
    parser.add_argument("--robust-budget", type=int, default=300,
                        help="ascents of the local search per robust refinement round (20-5000, default 300)")
    parser.add_argument("--min-probability", type=float, default=0.99,
                        help="robust criterion: probability of reaching the target orbit (0.5-1, default 0.99)")
    parser.add_argument("--min-wilson-low", type=float, default=0.95,
                        help="robust criterion: lower 95 %% Wilson bound (0-1, default 0.95)")
    parser.add_argument("--node-tolerance-deg", type=float, default=0.25,
                        help="target orbit: node error within this [deg] (0-10, default 0.25 as the campaign report)")
    parser.add_argument("--inclination-tolerance-deg", type=float, default=0.1,
                        help="target orbit: inclination error within this [deg] (0-10, default 0.1)")
    parser.add_argument("--seed", type=int, default=1, help="random seed of the dispersions (default 1)")
    parser.add_argument("--scheduler", help="Dask scheduler address (default: local processes)")
    parser.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    parser.add_argument("--out", type=Path, default=Path("results/sensitivity"), help="output folder")
    parser.add_argument("--quiet", action="store_true", help="no progress bars (the summary is printed)")
    args = parser.parse_args(argv)

    from nasp_drake.campaign.runs import RunRecordError
    from nasp_drake.runtime.executor import make_executor

    try:
        if not (args.campaign / "report").is_dir() or not (args.campaign / "runs").is_dir():
            raise ValueError(f"--campaign {args.campaign}: not a campaign folder (needs report/ and runs/, as "
                             "results/launch_window)")
        known = available_launch_times(args.campaign)
        for t0 in args.launch_time:
            if not any(math.isclose(t0, k) for k in known):
                raise ValueError(f"--launch-time {t0:g}: {args.campaign} has no selection there; accepted: "
                                 f"{', '.join(f'{k:g}' for k in known) or 'none'} s (report/selected_t0_*s.json)")
        if len(set(args.launch_time)) != len(args.launch_time):
            raise ValueError(f"--launch-time lists a launch time twice: {args.launch_time}")
        if not 200 <= args.draws <= 20000:
            raise ValueError(f"--draws must lie in [200, 20000] (the robust criterion needs at least 200), got {args.draws}")
        if not 10 <= args.screen_draws <= args.draws:
            raise ValueError(f"--screen-draws must lie in [10, --draws = {args.draws}], got {args.screen_draws}")
        if not 1 <= args.max_candidates <= 1000:
            raise ValueError(f"--max-candidates must lie in [1, 1000], got {args.max_candidates}")
        if not 0 <= args.robust_rounds <= 10:
            raise ValueError(f"--robust-rounds must lie in [0, 10], got {args.robust_rounds}")
        if not 20 <= args.robust_budget <= 5000:
            raise ValueError(f"--robust-budget must lie in [20, 5000] ascents, got {args.robust_budget}")
        if not 0.5 <= args.min_probability <= 1.0:
            raise ValueError(f"--min-probability must lie in [0.5, 1], got {args.min_probability:g}")
        if not 0.0 <= args.min_wilson_low <= 1.0:
            raise ValueError(f"--min-wilson-low must lie in [0, 1], got {args.min_wilson_low:g}")
        for flag, v in (("--node-tolerance-deg", args.node_tolerance_deg),
                        ("--inclination-tolerance-deg", args.inclination_tolerance_deg)):
            if not (math.isfinite(v) and 0.0 < v <= 10.0):
                raise ValueError(f"{flag} must lie in (0, 10] deg, got {v:g}")
        if not 0 <= args.seed < 2 ** 63:
            raise ValueError(f"--seed must lie in [0, 2^63), got {args.seed}")
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers must be at least 1, got {args.workers}")
        if args.out.exists() and not args.out.is_dir():
            raise ValueError(f"--out {args.out} is a file, not a folder")
        if args.scheduler is not None:
            from nasp_drake.runtime.executor import check_scheduler
            check_scheduler(args.scheduler)
        selections = [load_selection(args.campaign, t0) for t0 in args.launch_time]
        samples = dispersion_samples(args.draws, args.seed)
    except (ValueError, RunRecordError, OSError) as exc:
        parser.exit(2, f"error: {exc}\n")

    tol = (args.node_tolerance_deg, args.inclination_tolerance_deg)
    laws = list(dict.fromkeys(args.control_law))
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    started, load_before = time.time(), os.getloadavg()
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        study = Study(out, make_executor(args.scheduler, args.workers), args.quiet)
        oat, curves = one_at_a_time(study, selections, laws, tol)
        fd = finite_differences(study, selections, tol)
        draws, summaries, robust, cand_log = [], [], {}, []
        for sel in selections:
            law = sel.scenario.settings.control_law
            nominal = oat[(oat.launch_time_s == sel.launch_time_s) & (oat.control_law == law) & (oat.param == "none")]
            nominal_payload = float(nominal["payload_kg"].iloc[0]) if len(nominal) else float("nan")
            d = d_nom = mc_rows(study, sel, law, samples, args.draws, None, tol, "nominal")
            draws.append(d)
            summaries.append({"launch_time_s": sel.launch_time_s, "selection": "nominal", "control_law": law,
                              **mc_summary(d, nominal_payload)})
            # the same draws without the atmosphere's: what the other dispersions alone do
            d = mc_rows(study, sel, law, samples.drop(columns="density"), args.draws, None, tol,
                        "nominal, density not dispersed")
            draws.append(d)
            summaries.append({"launch_time_s": sel.launch_time_s, "selection": "nominal, density not dispersed",
                              "control_law": law, **mc_summary(d, nominal_payload)})
            cands = feasible_candidates(sel, *tol, args.max_candidates)
            from nasp_drake.gnc.decision import Decision
            names = [f.name for f in dataclasses.fields(Decision) if f.name != "lateral"]
            decisions = [Decision(**{n: float(r[n]) for n in names}, lateral=sel.decision.lateral)
                         for _, r in cands.iterrows()]

            def count_reached(indices, n, sel=sel, law=law, decisions=decisions):
                cases = [c for i in indices for c in monte_carlo_cases(sel, law, samples, n, decisions[i])]
                rows = study.run(cases)
                return [sum(1 for j in range(n) if (k * n + j) in rows and reached_orbit(rows[k * n + j], *tol))
                        for k in range(len(indices))]

            chosen, log = robust_search(len(decisions), count_reached, args.screen_draws, args.draws,
                                        args.min_probability, args.min_wilson_low)
            for row in log:
                c = cands.iloc[row["candidate"]]
                cand_log.append({"launch_time_s": sel.launch_time_s, **row, "payload_kg": float(c["payload_kg"]),
                                 "node_error_deg": float(c["node_error_deg"]), "apogee_margin_m": float(c["apogee_margin_m"]),
                                 "source": c["source"]})
            accepted = []  # (decision, source) of every candidate that passed
            if chosen is not None:
                accepted.append((decisions[chosen], cands.iloc[chosen]["source"]))
            # the robust refinement from the selection: the smooth problem with margins for what the dispersions
            # take (robust_refinement), the same draws as above
            if args.robust_rounds > 0 and len(nominal):
                k, decision, rlog, rtable = _refine_robust(study, sel, law, samples, tol, args, nominal.iloc[0], d_nom)
                for row in rlog:
                    cand_log.append({"launch_time_s": sel.launch_time_s, "source": "robust refinement", **row})
                if len(rtable):
                    rtable.to_csv(out / f"robust_refinement_{_t0_name(sel.launch_time_s)}.csv.gz", index=False)
                if decision is not None:
                    accepted.append((decision, f"robust refinement, round {k}"))
            info = {"nominal_payload_kg": nominal_payload, "chosen": None, "screened": len(log),
                    "refinement_rounds": sum(1 for r in cand_log if r["launch_time_s"] == sel.launch_time_s
                                             and r["source"] == "robust refinement")}
            # the accepted candidates flown again unperturbed with this code (the run's table may predate it);
            # the robust selection is the one with the most payload
            flown = [study.run([{**_base(sel, law, decision=dec), "levels": {}}])[0] for dec, _ in accepted]
            if accepted:
                best = int(np.argmax([float(f["payload_kg"]) for f in flown]))
                decision, source = accepted[best]
                dr = mc_rows(study, sel, law, samples, args.draws, decision, tol, "robust")
                draws.append(dr)
                s = mc_summary(dr, float(flown[best]["payload_kg"]))
                summaries.append({"launch_time_s": sel.launch_time_s, "selection": "robust", "control_law": law, **s})
                info.update(chosen=best, payload_kg=float(flown[best]["payload_kg"]),
                            unperturbed=_outcome(flown[best], tol), probability=s["probability"],
                            wilson_low=s["wilson_low"], wilson_high=s["wilson_high"], source=source,
                            decision=dataclasses.asdict(decision),
                            alternatives={src: float(f["payload_kg"]) for (_, src), f in zip(accepted, flown)})
                (out / f"robust_{_t0_name(sel.launch_time_s)}.json").write_text(
                    json.dumps(dataclasses.asdict(decision), indent=1) + "\n")
            else:  # no robust ascent here: an earlier study's file would say otherwise
                (out / f"robust_{_t0_name(sel.launch_time_s)}.json").unlink(missing_ok=True)
            robust[sel.launch_time_s] = info
    except KeyboardInterrupt:
        print(f"interrupted: the finished runs are kept in {out / 'runs' / 'results.jsonl'}; the same command flies "
              "the rest", file=sys.stderr, flush=True)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)

    draws = pd.concat(draws, ignore_index=True)
    mc = pd.DataFrame(summaries)
    oat.to_csv(out / "one_at_a_time.csv", index=False)
    fd.to_csv(out / "finite_differences.csv", index=False)
    mc.to_csv(out / "monte_carlo.csv", index=False)
    draws.to_csv(out / "monte_carlo_draws.csv", index=False, float_format="%.6g")
    pd.DataFrame(cand_log).to_csv(out / "robust_candidates.csv", index=False)
    plots = plot_families(out, oat, curves, [s.launch_time_s for s in selections], laws)
    plot_monte_carlo(out, draws, tol)
    wall = time.time() - started
    command = "python -m sensitivity.report " + " ".join(sys.argv[1:] if argv is None else argv)
    ctx = {"oat": oat, "fd": fd, "mc": mc, "candidates": cand_log, "selections": selections, "laws": laws, "tol": tol,
           "command": command.strip(), "commit": _commit(), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "wall_s": wall, "draws": args.draws, "seed": args.seed, "screen_draws": args.screen_draws,
           "max_candidates": args.max_candidates, "batch": 4, "min_probability": args.min_probability,
           "robust_rounds": args.robust_rounds, "robust_budget": args.robust_budget,
           "min_wilson_low": args.min_wilson_low, "robust": robust, "errors": study.errors}
    write_report(out, ctx)
    from nasp_drake.runtime.records import fingerprints, versions
    (out / "study.json").write_text(json.dumps({
        "command": ctx["command"], "commit": ctx["commit"], "started_utc": ctx["date"], "wall_s": wall,
        "load_average_before": load_before, "load_average_after": os.getloadavg(), "cpu_count": os.cpu_count(),
        "workers": args.workers, "campaign": str(args.campaign), "launch_times_s": args.launch_time, "laws": laws,
        "tolerances_deg": {"node": tol[0], "inclination": tol[1]}, "draws": args.draws, "seed": args.seed,
        "dispersions": [dataclasses.asdict(d) for d in DISPERSIONS], "fd_steps": FD_STEPS,
        "robust": {f"{k:g}": v for k, v in robust.items()}, "errors": study.errors, "plots": plots,
        "versions": versions(), "fingerprints": fingerprints(selections[0].tables)}, indent=1, default=float) + "\n")
    for _, r in mc.iterrows():
        print(f"t0 = {r['launch_time_s']:g} s, {r['selection']}: {r['reached']}/{r['draws']} reach the target orbit, "
              f"p = {r['probability']:.3f} [{r['wilson_low']:.3f}, {r['wilson_high']:.3f}], payload p05/p50 "
              f"{r['payload_p05_kg']:,.0f} / {r['payload_p50_kg']:,.0f} kg")
    for t0, info in robust.items():
        print(f"t0 = {t0:g} s: nominal {info['nominal_payload_kg']:,.0f} kg, robust "
              + (f"{info['payload_kg']:,.0f} kg" if info["chosen"] is not None else "none found")
              + f" ({info['screened']} candidate(s) screened)")
    print(f"wrote {out / 'report.md'} ({wall:.0f} s)")
    return 0 if not study.errors else 1


if __name__ == "__main__":
    sys.exit(main())
