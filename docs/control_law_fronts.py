"""The fixed optimisation of issue 12 under both control laws: numbers and both fronts on one plot.

    python docs/control_law_fronts.py ROBUST_RUN THESIS_RUN [--png docs/control_law_fronts.png]

Each argument is a campaign folder written by ``python -m nasp_drake.optimize --out DIR`` (its
``t0_*/seed_*/generations/gen_*.csv``, the population after each generation, gen_0000 the initial one). For
each law it prints the distinct population members over all generations, how many of them reach 120 km and how many of those are
feasible (not failed: payload > 0 within the Table 8.6 limits), the best payload, and the final
population's termination reasons; it plots the non-dominated feasible individuals of all generations
(f1 = 1 - payload fraction, f2 = orbit error, thesis eq 5.14) of both laws, with every feasible
individual in light colour.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from nasp_drake.gnc.decision import LONGITUDINAL_NAMES  # noqa: E402
from nasp_drake.campaign.pareto import feasible, non_dominated  # noqa: E402


def load_run(campaign: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(all evaluated individuals, deduplicated; the last generation) of the one run in ``campaign``."""
    runs = sorted(Path(campaign).glob("t0_*/seed_*"))
    if len(runs) != 1:
        raise SystemExit(f"{campaign}: expected one t0_*/seed_* run folder, found {len(runs)}")
    gens = sorted((runs[0] / "generations").glob("gen_*.csv"))
    if not gens:
        raise SystemExit(f"{runs[0]}: no generations/gen_*.csv")
    frames = [pd.read_csv(g).assign(generation=int(g.stem.split("_")[1])) for g in gens]
    everything = pd.concat(frames, ignore_index=True)
    names = [n for n in LONGITUDINAL_NAMES if n in everything.columns]
    unique = everything.drop_duplicates(subset=names).reset_index(drop=True)
    return unique, frames[-1]


def summary(label: str, unique: pd.DataFrame, last: pd.DataFrame) -> dict:
    reached = unique[unique["termination_reason"] == "target_altitude_reached"]
    ok = feasible(unique)
    out = {"law": label, "evaluated": len(unique), "reach_120_km": len(reached), "feasible": len(ok),
           "best_payload_kg": float(ok["payload_kg"].max()) if len(ok) else 0.0,
           "best_f2_of_feasible": float(ok["f2"].min()) if len(ok) else float("nan"),
           "last_generation_reasons": dict(Counter(last["termination_reason"]).most_common())}
    alpha = unique["termination_reason"].str.startswith("alpha").sum()
    out["alpha_endings"] = int(alpha)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("robust", type=Path, help="campaign folder of the --control-law robust run")
    parser.add_argument("thesis", type=Path, help="campaign folder of the --control-law thesis run")
    parser.add_argument("--png", type=Path, default=ROOT / "docs" / "control_law_fronts.png")
    args = parser.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for label, campaign, colour in (("robust", args.robust, "tab:blue"), ("thesis", args.thesis, "tab:red")):
        unique, last = load_run(campaign)
        s = summary(label, unique, last)
        print(f"{label:7s} distinct population members {s['evaluated']}, reach 120 km {s['reach_120_km']} (feasible {s['feasible']}), "
              f"best payload {s['best_payload_kg']:.0f} kg, alpha-limit endings {s['alpha_endings']}; "
              f"last generation: {s['last_generation_reasons']}")
        ok = feasible(unique)
        if len(ok):
            f = ok[["f1", "f2"]].to_numpy()
            front = ok[non_dominated(f)].sort_values("f1")
            ax.scatter(ok["f1"], ok["f2"], s=10, color=colour, alpha=0.25)
            ax.plot(front["f1"], front["f2"], "o-", color=colour, ms=5,
                    label=f"{label}: {s['feasible']} feasible, best payload {s['best_payload_kg']:.0f} kg")
    ax.set_xlabel("f1 = 1 - m_payload / m_take-off  [-]")
    ax.set_ylabel("f2 (orbit error, eq 5.14)  [-]")
    ax.set_yscale("log")
    ax.set_title("Population 24, 8 generations, seed 100, t0 = 0, thesis-ch8 masses")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.png, dpi=120)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
