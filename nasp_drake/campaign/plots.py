"""Plots of optimisation runs (matplotlib, PNG); imported only when plots are made.

What each shows (issue 16: plots an engineer would sign):

- ``pareto.png``: the final generation; the feasible front (distinct, non-dominated, not failed) as
  a line over the feasible points, failed individuals greyed (left, all; right, feasible only);
- ``convergence.png``: per generation, the best f1 and f2 among the feasible individuals (failed
  ones carry the penalty and never count), their mean, and the number of feasible individuals;
  integer generation ticks;
- ``altitude_velocity.png``: altitude against *airspeed*, the speed the dynamic-pressure and
  heat-flux limit lines are computed from (thesis Fig 9.14), with the pull-up and MECO marked;
- ``kepler.png``: Kepler elements against altitude with the target orbit's values as lines.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _integer_ticks(ax):
    from matplotlib.ticker import MaxNLocator
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def constraint_speed_lines(altitudes_m, dynamic_pressure_limit=95e3, heat_flux_limit=8e6, nose_radius=0.1):
    """Airspeed on the dynamic-pressure and heat-flux limits at each altitude (thesis Fig 9.14)."""
    from ..model.environment import us76
    from ..gnc.guidance import max_speed
    rho = us76(np.asarray(altitudes_m, dtype=float)).density
    v_q = np.sqrt(2.0 * dynamic_pressure_limit / rho)
    v_heat = np.array([max_speed(r, 1e300, heat_flux_limit, nose_radius) for r in rho])
    return v_q, v_heat


def airspeed(trajectory: pd.DataFrame) -> np.ndarray:
    """Airspeed [m/s] of a logged trajectory, from its dynamic pressure and the US76 density at its
    altitude (V = sqrt(2 q / rho)): the same atmosphere and speed as the limit lines."""
    from ..model.environment import us76
    rho = us76(np.clip(trajectory["altitude_m"].to_numpy(dtype=float), 0.0, None)).density
    return np.sqrt(2.0 * trajectory["dynamic_pressure_pa"].to_numpy(dtype=float) / rho)


def _failed(table: pd.DataFrame) -> np.ndarray:
    if "failed" in table:
        return table["failed"].astype(bool).to_numpy()
    return (table["termination_reason"] != "target_altitude_reached").to_numpy()


def _phase_events(df: pd.DataFrame):
    """(name, row index) of the pull-up start and of MECO (the coast phase) in a trajectory."""
    events = []
    if "phase" not in df:
        return events
    phase = df["phase"].astype(str).to_numpy()
    for name, label in (("pull_up", "pull-up"), ("coast", "MECO")):
        hits = np.flatnonzero(phase == name)
        if hits.size:
            events.append((label, int(hits[0])))
    return events


def run_plots(run_dir: Path, scenario, trajectories: dict, generation_files=None, decision_names=None, lateral=True):
    """The four plots of an optimisation run. ``generation_files``: the run's own generation tables in
    order (default: all in ``generations/``); only these are drawn, so no leftover ever reaches a plot.
    ``lateral=False``: the target RAAN is no objective (eq 5.18) and is not drawn."""
    from .pareto import pareto_front

    plt = _plt()
    run_dir = Path(run_dir)
    gens = list(generation_files) if generation_files is not None else sorted((run_dir / "generations").glob("gen_*.csv"))
    if gens:
        last = pd.read_csv(gens[-1])
        failed = _failed(last)
        front = pareto_front(last, decision_names)
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
        ax = axes[0]
        ax.scatter(last.loc[failed, "f1"], last.loc[failed, "f2"], s=12, c="0.75", marker="x",
                   label=f"failed ({int(failed.sum())}, penalty f1 = f2 = 1)")
        ax.scatter(last.loc[~failed, "f1"], last.loc[~failed, "f2"], s=14, c="tab:blue",
                   label=f"feasible ({int((~failed).sum())})")
        if not front.empty:
            ax.plot(front["f1"], front["f2"], "-o", c="m", ms=4, label=f"feasible front ({len(front)})")
        ax.set(xlabel="f1, normalised propellant (eq 5.17) [-]", ylabel="f2, target orbit (eq 5.18/5.30) [-]",
               title=f"final generation ({int(Path(gens[-1]).stem.split('_')[1])})")
        ax.legend(fontsize=8)
        ax = axes[1]
        if (~failed).any():
            ax.scatter(last.loc[~failed, "f1"], last.loc[~failed, "f2"], s=14, c="tab:blue")
            ax.plot(front["f1"], front["f2"], "-o", c="m", ms=4)
        else:
            ax.text(0.5, 0.5, "no feasible individual", ha="center", va="center", transform=ax.transAxes)
        ax.set(xlabel="f1 [-]", ylabel="f2 [-]", title="feasible individuals and their front (cf. thesis Fig 8.2)")
        fig.tight_layout()
        fig.savefig(run_dir / "pareto.png", dpi=120)
        plt.close(fig)

        rows = []
        for p in gens:
            t = pd.read_csv(p)
            ok = t[~_failed(t)]
            rows.append((int(Path(p).stem.split("_")[1]), len(ok), len(t),
                         ok["f1"].min() if len(ok) else np.nan, ok["f1"].mean() if len(ok) else np.nan,
                         ok["f2"].min() if len(ok) else np.nan, ok["f2"].mean() if len(ok) else np.nan))
        s = np.array(rows, dtype=float)
        fig, axes = plt.subplots(1, 3, figsize=(14, 4))
        for ax, k, name in ((axes[0], 3, "f1"), (axes[1], 5, "f2")):
            ax.plot(s[:, 0], s[:, k], "o-", ms=3, label="best feasible")
            ax.plot(s[:, 0], s[:, k + 1], "s--", ms=3, label="mean of feasible")
            ax.set(xlabel="generation", ylabel=f"{name} [-]", title=f"convergence of {name} (cf. thesis Fig 8.10)")
            _integer_ticks(ax)
            ax.legend(fontsize=8)
        axes[2].plot(s[:, 0], s[:, 1], "o-", ms=3)
        axes[2].set(xlabel="generation", ylabel="feasible individuals", ylim=(0, max(1.0, s[:, 2].max()) * 1.05),
                    title="individuals reaching 120 km within the limits")
        _integer_ticks(axes[2])
        from matplotlib.ticker import MaxNLocator
        axes[2].yaxis.set_major_locator(MaxNLocator(integer=True))
        fig.tight_layout()
        fig.savefig(run_dir / "convergence.png", dpi=120)
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 5))
    h = np.linspace(0.0, 120e3, 241)
    q_limit, heat_limit = scenario.settings.dynamic_pressure_limit, scenario.settings.heat_flux_limit
    v_q, v_heat = constraint_speed_lines(h, q_limit, heat_limit)
    ax.plot(v_q, h / 1e3, "k--", label=f"q = {q_limit / 1e3:g} kPa (Table 8.6)")
    ax.plot(v_heat, h / 1e3, "r--", label=f"heat flux = {heat_limit / 1e3:g} kW/m^2 (Table 8.6)")
    for name, df in trajectories.items():
        v = airspeed(df)
        line, = ax.plot(v, df["altitude_m"] / 1e3, label=name)
        for label, i in _phase_events(df):
            ax.plot(v[i], df["altitude_m"].iloc[i] / 1e3, "o" if label == "pull-up" else "s", c=line.get_color(), ms=6)
            ax.annotate(label, (v[i], df["altitude_m"].iloc[i] / 1e3), textcoords="offset points", xytext=(5, -10),
                        fontsize=7, color=line.get_color())
    ax.set(xlim=(0, 9000), ylim=(0, 125), xlabel="airspeed [m/s]", ylabel="altitude [km]",
           title="altitude against airspeed with the constraints (cf. thesis Fig 9.14)")
    if not trajectories:
        ax.text(0.5, 0.5, "no feasible individual to draw", ha="center", va="center", transform=ax.transAxes)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(run_dir / "altitude_velocity.png", dpi=120)
    plt.close(fig)

    from ..model.environment.earth import R_EARTH_MEAN
    target = scenario.target
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for name, df in trajectories.items():
        hkm = df["altitude_m"] / 1e3
        axes[0, 0].plot(hkm, df["semi_major_axis_m"] / 1e3, label=name)
        axes[0, 1].plot(hkm, df["eccentricity"], label=name)
        axes[1, 0].plot(hkm, df["inclination_deg"], label=name)
        axes[1, 1].plot(hkm, df["raan_deg"], label=name)
    targets = ((R_EARTH_MEAN + target.altitude) / 1e3, 0.0, math.degrees(target.inclination), math.degrees(target.raan))
    for k, (ax, label, value) in enumerate(zip(axes.ravel(), ("a [km]", "e [-]", "i [deg]", "RAAN [deg]"), targets)):
        if k < 3 or lateral:
            ax.axhline(value, c="k", ls=":", lw=1, label=f"target {value:.6g}")
        ax.set(xlabel="altitude [km]", ylabel=label)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    if not trajectories:
        fig.text(0.5, 0.5, "no feasible individual to draw", ha="center", va="center")
    fig.suptitle("Kepler elements against altitude, target orbit dotted (cf. thesis Fig 8.14)")
    fig.tight_layout()
    fig.savefig(run_dir / "kepler.png", dpi=120)
    plt.close(fig)
