"""Plot the pitch divergence of the centre of thesis Table 8.13 near the pull-up (thesis section 9.2.4).

    python docs/pull_up_oscillation.py          # writes docs/pull_up_oscillation.png

Flies the default nominal decision vector on the fast path and plots, over its last 150 s, the
flight-path angle against its reference, alpha against its command, both elevons and the thrust
elevation (whose saturation at 25 deg starts the divergence).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from nasp_drake.gnc.decision import nominal_decision
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.evaluate import evaluate
from nasp_drake.model.vehicle.data import load_vehicle


def main():
    result = evaluate(nominal_decision(), AscentScenario(), load_vehicle(), trajectory=True, log_every=1)
    df = result.trajectory
    df = df[df["t_s"] > df["t_s"].iloc[-1] - 150.0]
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    axes[0].plot(df["t_s"], df["flight_path_angle_deg"], label="gamma")
    axes[0].plot(df["t_s"], df["gamma_ref_deg"], "--", label="gamma_ref")
    axes[1].plot(df["t_s"], df["alpha_deg"], label="alpha")
    axes[1].plot(df["t_s"], df["alpha_cmd_deg"], "--", label="alpha_cmd")
    axes[2].plot(df["t_s"], df["elevon_left_deg"], label="left elevon")
    axes[2].plot(df["t_s"], df["elevon_right_deg"], label="right elevon")
    axes[3].plot(df["t_s"], df["thrust_elevation_deg"], label="thrust elevation")
    for ax, unit in zip(axes, ("deg", "deg", "deg", "deg")):
        ax.set_ylabel(unit)
        ax.legend(loc="upper left")
    axes[-1].set_xlabel("time [s]")
    last = df.iloc[-1]
    fig.suptitle(f"Centre of thesis Table 8.13: {result.termination_reason} at t = {result.time_s:.1f} s, "
                 f"h = {last['altitude_m'] / 1e3:.1f} km, Mach {last['mach']:.1f}")
    fig.tight_layout()
    out = Path(__file__).with_suffix(".png")
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
