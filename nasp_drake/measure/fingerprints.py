"""Bit-identity fingerprints of the fast and Drake paths on fixed cases (for changes that must not move a bit).

    python -m nasp_drake.measure.fingerprints OUT.json [--drake]     # fly the cases (about 2 minutes warm)
    python -m nasp_drake.measure.fingerprints --compare A.json B.json  # the cases flown or scored differently

Run from a source checkout (it reads examples/ and tests/data/launch_window_2e152c0/). Cases: the example ascent (both mass
presets), lateral decisions at t0 = -1 h and +1 h, elevon (0.5 deg) and thrust-vector (1 deg) biases, the
thesis control law on the example, a lateral case and a biased one, a failing ascent with both laws, 12 jittered
ascents flown as a batch (6 more with the thesis law), the launch-window selections of
tests/data/launch_window_2e152c0/selected.csv (the launch-window selections of commit 2e152c0) and, with --drake, the example through the Drake Diagram. Each case
records the hex of every float of the final state, f1, f2, payload and the Table 8.6 maxima, and (single
ascents) a hash of the whole per-step trajectory, so a change of any step shows. docs/fingerprints_326b0f8.json
holds the cases at commit 326b0f8.
"""

import dataclasses
import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[2]


def hx(a):
    return [float(v).hex() for v in np.ravel(a)]

def fp(r):
    return {"reason": r.termination_reason, "steps": round(r.time_s / 0.1), "final": hx(r.final_state),
            "f1": float(r.f1).hex(), "f2": float(r.f2).hex(), "payload": float(r.payload_kg).hex(),
            "maxima": hx([r.max_dynamic_pressure_pa, r.max_heat_flux_wm2, r.max_axial_acceleration_g0])}

def main(out, drake=False):
    from ..gnc.decision import Decision
    from ..gnc.settings import GncSettings
    from ..model.vehicle import model as M
    from ..model.vehicle.data import load_vehicle
    from ..model.vehicle.tables import DEFAULT_TABLE_DIR
    from ..outcome.objectives import TargetOrbit
    from ..simulation.evaluate import evaluate, evaluate_batch
    from ..simulation.scenario import AscentScenario

    veh = load_vehicle(DEFAULT_TABLE_DIR)
    ex = Decision.from_json(ROOT / "examples/decision_t0_0_reaches_orbit.json")
    # the settings of commit 326b0f8, written out, so that a change of a default does not read as a change of the
    # integration: the thesis-ch4 masses and the thesis's along-velocity insertion (the only one then)
    sc = AscentScenario(take_off_mass_kg=136079.0, empty_mass_kg=59968.0, insertion="thesis")
    res = {}
    def case(name, d, s):
        r = evaluate(d, s, veh, trajectory=True, log_every=1)
        f = fp(r)
        f["traj_sha"] = hashlib.sha256(pd.util.hash_pandas_object(r.trajectory.select_dtypes("number"), index=False).values.tobytes()).hexdigest()
        res[name] = f
        print(name, r.termination_reason, r.payload_kg, flush=True)
    case("example", ex, sc)
    case("example_ch8", ex, dataclasses.replace(sc, take_off_mass_kg=133800.0, empty_mass_kg=58968.0))
    lat = dataclasses.replace(ex, lateral=True, delta_i0_deg=-20.0, steepness=3.0, x_half=0.6)
    case("lateral_m1h", lat, dataclasses.replace(sc, launch_time_s=-3600.0))
    case("lateral_p1h", dataclasses.replace(lat, delta_i0_deg=20.0), dataclasses.replace(sc, launch_time_s=3600.0))
    b = [0.0] * 9; b[M.U_ELEVON_LEFT] = math.radians(0.5); b[M.U_ELEVON_RIGHT] = math.radians(0.5)
    case("elevon_bias", ex, dataclasses.replace(sc, actuator_bias=tuple(b)))
    b = [0.0] * 9; b[M.U_THRUST_ELEVATION] = math.radians(1.0)
    case("tvc_bias", ex, dataclasses.replace(sc, actuator_bias=tuple(b)))
    th = dataclasses.replace(sc, settings=GncSettings(control_law="thesis"))
    case("thesis_example", ex, th)
    case("thesis_lateral_p1h", dataclasses.replace(lat, delta_i0_deg=20.0), dataclasses.replace(th, launch_time_s=3600.0))
    case("thesis_tvc_bias", ex, dataclasses.replace(th, actuator_bias=tuple(b)))
    nom = Decision.from_vector(np.array([20, 25, 3.5, 0.1, 0.1, 0.1, 0.5, 0.5, 0.5, 45, 60, 0.8], float))
    case("failing_low_alpha", nom, sc)
    case("thesis_failing_low_alpha", nom, th)
    rng = np.random.default_rng(7)
    jit = []
    for _ in range(12):
        jit.append(dataclasses.replace(ex, **{f"gamma_{k}_deg": getattr(ex, f"gamma_{k}_deg") * (1 + 0.1 * rng.uniform(-1, 1)) for k in range(1, 7)}))
    for i, r in enumerate(evaluate_batch(jit, sc, veh)):
        res[f"batch_{i}"] = fp(r)
    for i, r in enumerate(evaluate_batch(jit[:6], th, veh)):
        res[f"thesis_batch_{i}"] = fp(r)
    # the launch-window selections of commit 2e152c0, kept as fixed cases (tests/data): the committed campaign moves on
    sel = pd.read_csv(ROOT / "tests/data/launch_window_2e152c0/selected.csv")
    meta = json.load(open(ROOT / "tests/data/launch_window_2e152c0/run_t0_0s.json"))
    names = meta["decision_names"]
    for _, row in sel.iterrows():
        s = dataclasses.replace(sc, launch_time_s=float(row.launch_time_s), take_off_mass_kg=133800.0, empty_mass_kg=58968.0,
                                target=TargetOrbit()._replace(raan=float(meta["target_orbit"]["raan_rad"])))
        d = Decision.from_vector(row[names].to_numpy(float), lateral=True)
        case(f"window_{int(row.launch_time_s)}", d, s)
    if drake:
        from ..simulation.runner import simulate
        r = simulate(sc, ex, path="drake")  # the same explicit settings
        res["drake_example"] = fp(r)
        print("drake", r.termination_reason)
    Path(out).write_text(json.dumps(res, indent=0, sort_keys=True))
    print(len(res), "cases", flush=True)


#: what each case records of its integration (the ascent as flown) and of its scoring (objectives at the end)
INTEGRATION_FIELDS = ("reason", "steps", "final", "maxima", "traj_sha")
OBJECTIVE_FIELDS = ("f1", "f2", "payload")


def compare(a, b, fields=INTEGRATION_FIELDS + OBJECTIVE_FIELDS) -> list:
    """Names of the cases whose ``fields`` differ between two files (a case missing in one counts)."""
    x, y = json.loads(Path(a).read_text()), json.loads(Path(b).read_text())
    return sorted(k for k in set(x) | set(y)
                  if k not in x or k not in y or any(x[k].get(f) != y[k].get(f) for f in fields))


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--compare":
        flown = compare(sys.argv[2], sys.argv[3], INTEGRATION_FIELDS)
        scored = compare(sys.argv[2], sys.argv[3], OBJECTIVE_FIELDS)
        print(f"{len(flown)} case(s) flown differently (final state, steps, maxima or any step of the trajectory)"
              + (": " + ", ".join(flown) if flown else ""))
        print(f"{len(scored)} case(s) scored differently (f1, f2 or payload)" + (": " + ", ".join(scored) if scored else ""))
        sys.exit(1 if flown or scored else 0)
    if len(sys.argv) < 2 or sys.argv[1].startswith("-") and sys.argv[1] != "--drake":
        sys.exit(__doc__)
    main(sys.argv[1], "--drake" in sys.argv)
