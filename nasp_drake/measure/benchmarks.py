"""Speed benchmarks on the example ascent: the fast path, its plant floor, the Drake path and a batch
(``python -m nasp_drake.benchmarks``; its help lists the keys; method: docs/speed.md).
"""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np

from ..model import budget as B
from ..runtime.jit import copy_into, kernel
from ..simulation.fast import evaluate_at, plant_step
from ..model.vehicle import aerodynamics as A
from ..model.vehicle import bundle as V


@kernel
def bare_rk4_with_lookups(x, n_steps, dt, veh, point):
    """RK4 of a trivial 14-state system (``x``, advanced in place) making the fused lookups of a closed-loop step
    and no physics; returns their sum."""
    acc = 0.0
    for i in range(n_steps):
        mach = 0.5 + 20.0 * i / n_steps
        alpha = 0.02 + 0.01 * ((i % 50) / 50.0)
        phi = 0.5 + 0.3 * ((i % 70) / 70.0)
        q = 20000.0 + 50000.0 * ((i % 90) / 90.0)
        # 4 RK4 stages and the post-step evaluation: full model lookups
        for stage in range(5):
            m = mach + 1e-4 * stage
            A.aero_partial_coefficients(veh, point, m, alpha, 0.001, 0.01, 0.012, 0.001, 1e-4, 1e-4, 1e-4)
            acc += point.partial[A.COEFF_DRAG]
            if m <= A.CANARD_MACH_LIMIT:
                V.point_locate_canard(veh, point, m, 0.01, alpha)
                acc += V.canard_value(veh, point, V.CA_CD) + V.canard_value(veh, point, V.CA_CL) \
                    + V.canard_value(veh, point, V.CA_CM)
            acc += V.engine_value(veh, point, V.EN_CT, m, q, phi) + V.isp_value(veh, point, m, q, phi)
            for j in range(x.shape[0]):
                x[j] += dt * 0.2 * (1e-12 * acc - 1e-6 * x[j])
        # G&C: two engine/canard re-evaluations and the derivative lookups
        for k in range(2):
            acc += V.engine_value(veh, point, V.EN_CT, mach, q, phi + 0.01 * k) + V.isp_value(veh, point, mach, q, phi)
        acc += V.engine_value(veh, point, V.EN_DCT_DPHI, mach, q, phi)
        acc += V.basic_value(veh, point, V.BASIC_CD) + V.basic_value(veh, point, V.BASIC_CL) \
            + V.basic_value(veh, point, V.BASIC_CM) + V.basic_value(veh, point, V.BASIC_DCL_DALPHA)
        for s in range(3):
            for k in range(V.SC_DCD_DDELTA, V.SC_SIZE):
                acc += V.surface_value(veh, point, s, k)
    return acc


@kernel
def plant_replay(states, actuators, dt, params, veh, termination_limits, work, x, x_new, env, loads, point, budget):
    """The plant's share of the example ascent: from each logged state, with the step's actuators, the fast path's
    own plant step (fast.plant_step: RK4 with the delta-V budget, the post-step evaluation, the termination
    check); no G&C. The cost any closed-loop ascent of this model and integrator pays per step."""
    acc = 0
    for i in range(states.shape[0]):
        # the loop's post-step evaluation is at the next logged state (bit for bit, as flown); plant_step expects an
        # evaluation at x, as the loop leaves it
        fresh = i == 0
        for k in range(x.shape[0]):
            if x[k] != states[i, k]:
                fresh = True
        copy_into(x, states[i])
        if fresh:
            evaluate_at(x, actuators[i], params, veh, env, point, loads)
        acc += plant_step(x, actuators[i], (i + 1) * dt, dt, params, veh, work, x_new, env, point, loads, budget,
                          termination_limits)
    return acc


#: the child of :func:`cold_start`: import the package, load the vehicle, fly the example once, print the times.
#: Written for this package and for its layout before the layers (commit 326b0f8), so that the same child
#: measures both.
_FIRST_ASCENT_CHILD = """
import json, time
t0 = time.perf_counter()
import nasp_drake
from pathlib import Path
try:
    from nasp_drake.simulation.scenario import AscentScenario
    from nasp_drake.model.vehicle.data import load_vehicle
    from nasp_drake.gnc.decision import Decision
except ImportError:
    from nasp_drake.simulation.evaluate import AscentScenario
    from nasp_drake.vehicle.data import load_vehicle
    from nasp_drake.decision import Decision
from nasp_drake.simulation.evaluate import evaluate
vehicle = load_vehicle()
decision = Decision.from_json(Path(nasp_drake.__file__).resolve().parents[1] / "examples"
                              / "decision_t0_0_reaches_orbit.json")
t1 = time.perf_counter()
result = evaluate(decision, AscentScenario(), vehicle)
t2 = time.perf_counter()
print(json.dumps({"package": nasp_drake.__file__, "first_ascent_s": t2 - t1, "in_process_s": t2 - t0,
                  "reason": result.termination_reason, "final_state": [float(v).hex() for v in result.final_state]}))
"""


def cold_start(cache_root=None) -> dict:
    """The first ascent of a new process with a fresh, empty kernel cache: a child process with
    ``NASP_DRAKE_CACHE`` pointing at a new temporary folder (``NUMBA_CACHE_DIR`` unset) imports the package,
    loads the vehicle and flies the example once; then the same child again on the now filled cache.

    ``cold_start_s``: the child's wall time, interpreter start to the end of the first ascent (what a newcomer
    waits for before the first result); ``warm_start_s``: the same with the cache of the first child;
    ``*_first_ascent_s``: the ascent call alone (compilation or cache loading and the flight)."""
    import json
    import shutil
    import subprocess
    import sys
    import tempfile

    from ..runtime.kernel_cache import CACHE_ENV

    folder = tempfile.mkdtemp(prefix="nasp_drake_cold_", dir=cache_root)
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env[CACHE_ENV] = folder
    out = {}
    try:
        for key in ("cold", "warm"):
            t = time.perf_counter()
            # cwd: the cache folder, so that the child imports the package of PYTHONPATH / the environment,
            # not one in the caller's working directory (``python -c`` puts the working directory first)
            done = subprocess.run([sys.executable, "-c", _FIRST_ASCENT_CHILD], env=env, capture_output=True, text=True,
                                  check=True, cwd=folder)
            out[f"{key}_start_s"] = time.perf_counter() - t
            child = json.loads(done.stdout.strip().splitlines()[-1])
            out[f"{key}_start_first_ascent_s"] = child["first_ascent_s"]
            out[f"{key}_start_reason"] = child["reason"]
        out["cold_start_package"] = child["package"]
        out["cold_start_load_average"] = os.getloadavg()[0]
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return out


def _example_decision():
    from pathlib import Path

    from ..gnc.decision import Decision, nominal_decision
    example = Path(__file__).resolve().parents[2] / "examples" / "decision_t0_0_reaches_orbit.json"
    return Decision.from_json(example) if example.exists() else nominal_decision()


def _jittered(decision, n, seed=7):
    """n decisions around ``decision`` (gamma nodes +-10 %): ascents of different lengths, some failing."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        changes = {f"gamma_{k}_deg": getattr(decision, f"gamma_{k}_deg") * (1.0 + 0.1 * rng.uniform(-1, 1))
                   for k in range(1, 7)}
        out.append(dataclasses.replace(decision, **changes))
    return out


def run(batch=64, repeats=5, skip_drake=False, table_dir=None, say=print, skip_cold_start=False) -> dict:
    import numba

    from ..simulation.builders import build_ascent_diagram
    from ..simulation.scenario import AscentScenario
    from ..simulation.evaluate import evaluate, evaluate_batch
    from ..simulation.rk4 import FixedStepRK4Simulator
    from ..model.vehicle import model as M
    from ..model.vehicle.data import load_vehicle
    from ..model.vehicle.tables import DEFAULT_TABLE_DIR

    load_before = os.getloadavg()[0]
    vehicle = load_vehicle(table_dir or DEFAULT_TABLE_DIR)
    decision = _example_decision()
    scenario = AscentScenario()
    out = {"cores": os.cpu_count(), "numba_threads": numba.config.NUMBA_NUM_THREADS}

    say("fast path: first call (compilation or cache load) ...")
    t = time.perf_counter()
    first = evaluate(decision, scenario, vehicle)
    out["fast_first_call_s"] = time.perf_counter() - t
    steps = int(round(first.time_s / scenario.dt_s))
    out["steps"] = steps
    # The fast path and its plant floor (the example's own RK4 steps and post-step evaluations replayed at the
    # flown states and actuators, no G&C) are timed in alternation, so that a slow spell of a shared machine
    # lands on both and their ratio holds; the minimum of the repeats is reported.
    from ..simulation.fast import LOG_CMD, LOG_U, LOG_X, new_step_scratch, simulate_closed_loop
    x0 = scenario.initial_vector(decision)
    params = vehicle.params(scenario.initial_conditions(decision).earth_rotation_angle())
    flown = simulate_closed_loop(x0, np.zeros(M.U_SIZE), scenario.dt_s, steps, 1, params,
                                 decision.gnc(scenario.settings), vehicle.bundle, scenario.limits(), 1,
                                 np.zeros(M.U_SIZE))[6]  # every step logged: the flown states and actuators
    states = np.ascontiguousarray(flown[:-1, LOG_X:LOG_U])
    actuators = np.ascontiguousarray(flown[1:, LOG_U:LOG_CMD])  # row k+1 holds the commands of step k -> k+1
    replay_args = (states, actuators, scenario.dt_s, params, vehicle.bundle, scenario.limits(), new_step_scratch(),
                   np.empty(M.X_SIZE), np.empty(M.X_SIZE), np.empty(M.E_SIZE), np.empty(M.L_SIZE), V.new_aero_point(),
                   np.zeros(B.B_SIZE))
    plant_replay(*replay_args)
    scale = steps / states.shape[0]
    times, cpu, plant, plant_cpu = [], [], [], []
    for k in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        warm = evaluate(decision, scenario, vehicle)
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
        t, c = time.perf_counter(), time.process_time()
        plant_replay(*replay_args)
        plant.append((time.perf_counter() - t) * scale)
        plant_cpu.append((time.process_time() - c) * scale)
        say(f"  run {k + 1}/{repeats}: fast path {times[-1]:.3f} s ({warm.termination_reason}, {steps} steps), "
            f"plant floor {plant[-1]:.3f} s")
    out["fast_s_per_ascent"] = min(times)
    out["fast_us_per_step"] = min(times) / steps * 1e6
    # CPU time of this (single-threaded) process: less sensitive than the wall clock to other jobs' load
    out["fast_cpu_s_per_ascent"] = min(cpu)
    out["plant_floor_s_per_ascent"] = min(plant)
    out["plant_floor_cpu_s_per_ascent"] = min(plant_cpu)
    out["fast_over_plant_floor"] = out["fast_s_per_ascent"] / out["plant_floor_s_per_ascent"]
    out["fast_over_plant_floor_cpu"] = out["fast_cpu_s_per_ascent"] / out["plant_floor_cpu_s_per_ascent"]
    say(f"  fast path {out['fast_s_per_ascent']:.3f} s, plant floor {out['plant_floor_s_per_ascent']:.3f} s per "
        f"ascent: fast / plant floor = {out['fast_over_plant_floor']:.2f} (the G&C chain's share of a step: "
        f"{1.0 - 1.0 / out['fast_over_plant_floor']:.0%})")

    say("floor: bare RK4 loop with the step's fused lookups ...")
    point = V.new_aero_point()
    bare_rk4_with_lookups(x0.copy(), 10, 0.1, vehicle.bundle, point)
    bare, bare_cpu = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        bare_rk4_with_lookups(x0.copy(), steps, 0.1, vehicle.bundle, point)
        bare.append(time.perf_counter() - t)
        bare_cpu.append(time.process_time() - c)
    out["bare_lookup_s_per_ascent"] = min(bare)
    out["bare_lookup_cpu_s_per_ascent"] = min(bare_cpu)
    out["fast_over_floor"] = out["fast_s_per_ascent"] / out["bare_lookup_s_per_ascent"]
    out["fast_over_floor_cpu"] = out["fast_cpu_s_per_ascent"] / out["bare_lookup_cpu_s_per_ascent"]
    say(f"  floor {min(bare):.3f} s per ascent; fast path / floor = {out['fast_over_floor']:.2f}")

    if not skip_drake:
        say("Drake path: the example ascent through the Diagram (one run; first builds and compiles) ...")
        params = vehicle.params(scenario.initial_conditions(decision).earth_rotation_angle())
        d = build_ascent_diagram(vehicle, params, decision.gnc(scenario.settings))
        warmup = FixedStepRK4Simulator(d.diagram, d.create_context(x0, np.zeros(M.U_SIZE)), dt=scenario.dt_s,
                                       limits=scenario.limits(), probe=d.probe)
        warmup.run(1.0)
        sim = FixedStepRK4Simulator(d.diagram, d.create_context(x0, np.zeros(M.U_SIZE)), dt=scenario.dt_s,
                                    limits=scenario.limits(), probe=d.probe)
        progress_every = max(steps // 5, 1)

        def progress(done, total):
            if done % progress_every == 0:
                say(f"  Drake path: {done} steps ...")

        t, c = time.perf_counter(), time.process_time()
        res = sim.run(scenario.duration_s, progress=progress)
        out["drake_s_per_ascent"] = time.perf_counter() - t
        out["drake_cpu_s_per_ascent"] = time.process_time() - c
        out["drake_us_per_step"] = out["drake_s_per_ascent"] / max(res.steps, 1) * 1e6
        # the diagram's continuous state also holds the delta-V budget: compare the plant's 14 states
        plant_state = d.plant_state(sim.context)
        out["drake_matches_fast"] = bool(res.reason == warm.termination_reason and np.max(
            np.abs(plant_state - warm.final_state) / np.maximum(np.abs(plant_state), 1.0)) < 1e-9)
        say(f"  Drake path {out['drake_s_per_ascent']:.2f} s ({res.reason}); same final state as the fast path: "
            f"{out['drake_matches_fast']}")
    else:
        out["drake_s_per_ascent"] = None

    decisions = _jittered(decision, batch)
    evaluate_batch(decisions[:2], scenario, vehicle)
    threads = numba.get_num_threads()
    say(f"batch of {batch} jittered ascents on {threads} threads and on 1 thread, in alternation, {repeats} times ...")
    load_batch = os.getloadavg()[0]
    walls_all, cpus_all, walls_one, cpus_one = [], [], [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        results = evaluate_batch(decisions, scenario, vehicle)
        walls_all.append(time.perf_counter() - t)
        cpus_all.append(time.process_time() - c)
        numba.set_num_threads(1)
        try:
            t, c = time.perf_counter(), time.process_time()
            evaluate_batch(decisions, scenario, vehicle)
            walls_one.append(time.perf_counter() - t)
            cpus_one.append(time.process_time() - c)
        finally:
            numba.set_num_threads(threads)
    # the minimum of the repeats, as for the single ascent: this machine's speed moves from one minute to the next
    i_all, i_one = int(np.argmin(walls_all)), int(np.argmin(walls_one))
    t_all, c_all, t_one, c_one = walls_all[i_all], cpus_all[i_all], walls_one[i_one], cpus_one[i_one]
    say(f"  {t_all:.2f} s on {threads} threads (CPU {c_all:.2f} s), {t_one:.2f} s on 1 thread (minima of {repeats})")
    out["batch_size"] = batch
    out["batch_repeats"] = repeats
    out["batch_wall_s_all_cores"] = walls_all
    out["batch_wall_s_one_thread"] = walls_one
    out["batch_speedups_by_repeat"] = [o / a for a, o in zip(walls_all, walls_one)]
    out["batch_ascents_per_s"] = batch / t_all
    out["batch_one_thread_ascents_per_s"] = batch / t_one
    out["batch_speedup_all_cores_vs_one"] = t_one / t_all
    # On a shared machine the wall-clock ratio is capped by the cores the other jobs leave free. The
    # CPU times tell the batch's own parallel overhead apart: ``batch_cpu_overhead`` (CPU of the
    # threaded batch / CPU on one thread) near 1 means no extra work; ``batch_cores_used`` (CPU / wall
    # of the threaded batch) is how many cores it actually got.
    out["batch_cpu_s"] = [c_all, c_one]
    out["batch_cpu_overhead"] = c_all / c_one
    out["batch_cores_used"] = c_all / t_all
    out["batch_load_average_before"] = load_batch
    out["batch_mean_steps"] = float(np.mean([r.time_s / scenario.dt_s for r in results]))
    say(f"  all cores / one = {out['batch_speedup_all_cores_vs_one']:.2f} (by repeat: "
        f"{', '.join(f'{v:.2f}' for v in out['batch_speedups_by_repeat'])})")
    out["campaign_450k_hours_projected"] = 450_000 / out["batch_ascents_per_s"] / 3600.0
    if skip_cold_start:
        out["cold_start_s"] = None
    else:
        say("first ascent of a new process with a fresh, empty kernel cache (compiles every kernel it uses) ...")
        out.update(cold_start())
        say(f"  cold start {out['cold_start_s']:.1f} s (warm cache: {out['warm_start_s']:.1f} s)")
    out["load_average"] = [load_before, os.getloadavg()[0]]
    return out
