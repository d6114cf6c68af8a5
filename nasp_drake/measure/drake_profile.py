"""Per-step breakdown of the Drake path on the example ascent (printed numbers, not a test).

    python -m nasp_drake.measure.drake_profile [--duration 300] [--repeats 2] [--json]

Runs the closed-loop ascent Diagram with our RK4 simulator for ``--duration`` seconds of flight and
reports, per RK4 step: the wall time of the discrete update (the G&C chain of thesis Fig 7.5 read by
the actuator hold, and the phase latch), of the four derivative evaluations, of the post-step probe
(termination inputs), and of the rest (RK4 arithmetic, termination check, loop); then, from a
cProfile pass, the port and cache evaluations, the Python callbacks of the LeafSystems and the
compiled-kernel calls per step.

``framework_floor_us_per_step`` is the same Diagram and simulator with every compiled kernel call of
the systems (plant, environment, budget rates, phase latch, the four G&C stages) and the termination
check replaced by a no-op (:func:`strip_kernels`): the port evaluations, caches, Python callbacks and
RK4 loop alone, what this Diagram costs before any physics runs. It is timed in alternation with the
real run (the minimum of ``repeats`` each); ``kernels_us_per_step`` is the difference. The fast path
runs the same kernels in one compiled loop (docs/speed.md).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import sys
import time

import numpy as np

#: the LeafSystem modules whose Python functions count as callbacks
_SYSTEM_FILES = ("plant.py", "environment.py", "gnc.py")
#: names of the compiled kernels the LeafSystems and the simulator call
_KERNELS = ("plant_derivatives", "vehicle_loads", "environment_kernel", "budget_rates", "stage_throttle", "stage_trim",
            "stage_attitude_guidance", "stage_attitude_control", "phase_for", "phase_switch_share", "blend_next_phase",
            "termination_code", "rk4_stage_state", "rk4_combine")


def _no_kernel(*args):
    return 0  # RUNNING for the termination check, the ascent phase for the latch; ignored elsewhere


def strip_kernels(diagram, simulator) -> list[str]:
    """Replace every compiled kernel entry point held by the systems of ``diagram`` and by ``simulator``
    (those made by systems.compiled.entry_point) with a no-op; returns "system.attribute (kernel)" for each.

    The RK4 arithmetic of the simulator stays (it is the loop's own work); with the derivatives left at
    their initial zeros the state does not move, so every step makes the same calls as a real one.
    """
    from ..simulation.integrator import rk4_combine, rk4_stage_state
    from ..systems.compiled import kernel_name

    keep = {rk4_combine.__name__, rk4_stage_state.__name__}
    replaced = []
    for owner, label in [(s, s.get_name()) for s in diagram.GetSystems()] + [(simulator, "simulator")]:
        for attr, value in list(vars(owner).items()):
            name = kernel_name(value)
            if name is not None and name not in keep:
                setattr(owner, attr, _no_kernel)
                replaced.append(f"{label}.{attr} ({name})")
    return replaced


def profile(duration_s=300.0, table_dir=None, repeats=2) -> dict:
    from .benchmarks import _example_decision
    from ..simulation.builders import build_ascent_diagram
    from ..simulation.scenario import AscentScenario
    from ..simulation.rk4 import FixedStepRK4Simulator
    from ..model.vehicle import model as M
    from ..model.vehicle.data import load_vehicle
    from ..model.vehicle.tables import DEFAULT_TABLE_DIR

    if not (duration_s > 0.0 and np.isfinite(duration_s)):
        raise ValueError(f"duration_s must be a positive number of seconds, got {duration_s!r}")
    vehicle = load_vehicle(table_dir or DEFAULT_TABLE_DIR)
    decision, scenario = _example_decision(), AscentScenario()
    x0 = scenario.initial_vector(decision)
    params = vehicle.params(scenario.initial_conditions(decision).earth_rotation_angle())
    d = build_ascent_diagram(vehicle, params, decision.gnc(scenario.settings))

    def simulator():
        return FixedStepRK4Simulator(d.diagram, d.create_context(x0, np.zeros(M.U_SIZE)), dt=scenario.dt_s,
                                     limits=scenario.limits(), probe=d.probe)

    simulator().run(1.0)  # kernels loaded or compiled
    parts = {"update": 0.0, "derivatives": 0.0, "probe": 0.0}
    sim = simulator()

    def timed(name, f):
        def call(*args):
            t = time.perf_counter()
            result = f(*args)
            parts[name] += time.perf_counter() - t
            return result
        return call

    sim.apply_discrete_updates = timed("update", sim.apply_discrete_updates)
    sim._f = timed("derivatives", sim._f)
    sim.probe = timed("probe", sim.probe)
    t, c = time.perf_counter(), time.process_time()
    run = sim.run(duration_s)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    n = max(run.steps, 1)

    # the framework floor, in alternation with plain real runs of the same steps (the VM's clock drifts)
    floor_diagram = build_ascent_diagram(vehicle, params, decision.gnc(scenario.settings))
    real_us, floor_us = [], []  # plain runs only: the instrumented one above pays for its timers
    for _ in range(max(int(repeats), 1)):
        floor_sim = FixedStepRK4Simulator(floor_diagram.diagram, floor_diagram.create_context(x0, np.zeros(M.U_SIZE)),
                                          dt=scenario.dt_s, limits=scenario.limits(), probe=floor_diagram.probe)
        strip_kernels(floor_diagram.diagram, floor_sim)
        t = time.perf_counter()
        floor_sim.run(run.steps * scenario.dt_s)
        floor_us.append((time.perf_counter() - t) / n * 1e6)
        real_sim = simulator()
        t = time.perf_counter()
        real_sim.run(run.steps * scenario.dt_s)
        real_us.append((time.perf_counter() - t) / n * 1e6)
    out = {"steps": run.steps, "us_per_step": wall / n * 1e6, "cpu_us_per_step": cpu / n * 1e6,
           "update_us": parts["update"] / n * 1e6, "four_derivatives_us": parts["derivatives"] / n * 1e6,
           "probe_us": parts["probe"] / n * 1e6,
           "rk4_arithmetic_termination_loop_us": (wall - sum(parts.values())) / n * 1e6,
           "real_min_us_per_step": min(real_us), "framework_floor_us_per_step": min(floor_us),
           "kernels_us_per_step": min(real_us) - min(floor_us)}

    sim = simulator()
    profiler = cProfile.Profile()
    profiler.enable()
    counted = sim.run(min(duration_s, 100.0))
    profiler.disable()
    per_step = {}
    for (filename, _, name), stats in pstats.Stats(profiler).stats.items():
        key = name if filename == "~" else f"{os.path.basename(filename)}:{name}"
        per_step[key] = per_step.get(key, 0.0) + stats[1] / max(counted.steps, 1)
    out["evaluations_per_step"] = sum(v for k, v in per_step.items() if k.endswith("framework.Eval>"))
    out["python_callbacks_per_step"] = sum(v for k, v in per_step.items() if k.split(":")[0] in _SYSTEM_FILES)
    out["kernel_calls_per_step"] = sum(v for k, v in per_step.items()
                                       if any(k.endswith(f".{name}>") or k.endswith(f":{name}") for name in _KERNELS))
    out["load_average"] = os.getloadavg()[0]
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.measure.drake_profile", description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=300.0, help="seconds of flight (default 300)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--tables", default=None, help="directory of the vehicle tables")
    parser.add_argument("--repeats", type=int, default=2,
                        help="alternating repeats of the real run and of the framework floor (default 2)")
    args = parser.parse_args(argv)
    if not (args.duration > 0.0):
        parser.exit(2, f"error: --duration must be a positive number of seconds, got {args.duration}\n")
    if args.repeats < 1:
        parser.exit(2, f"error: --repeats must be a positive integer, got {args.repeats}\n")
    result = profile(args.duration, args.tables, args.repeats)
    if args.json:
        print(json.dumps(result))
    else:
        width = max(len(k) for k in result)
        print("\n".join(f"{k:<{width}}  {v:.2f}" if isinstance(v, float) else f"{k:<{width}}  {v}"
                        for k, v in result.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
