"""The Drake Diagram and the fast path fly the same trajectory through every phase (seconds, TM data).

Short runs start from states recorded on a fast-path ascent of the example decision vector, just
before the events: the canard-to-thrust-vector trim hand-over at Mach 0.9 (ascent), the pull-up
altitude (ascent -> pull-up) and the cut-off altitude (pull-up -> coast with RCS). Each run starts
with the held actuator commands of that instant and the Earth's orientation of that instant.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from nasp_drake.gnc.decision import Decision
from nasp_drake.gnc import layout as C
from nasp_drake.simulation import fast
from nasp_drake.simulation.builders import build_ascent_diagram
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.rk4 import FixedStepRK4Simulator
from nasp_drake.model.vehicle import model as M
from nasp_drake.model.vehicle.data import cached_vehicle

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "decision_t0_0_reaches_orbit.json"
SEGMENT_STEPS = 120  # 12 s of flight from each start


@pytest.fixture(scope="module")
def ascent():
    vehicle = cached_vehicle()
    decision = Decision.from_json(EXAMPLE)
    scenario = AscentScenario()
    params = vehicle.params(scenario.initial_conditions(decision).earth_rotation_angle())
    gnc = decision.gnc(scenario.settings)
    n = int(round(scenario.duration_s / scenario.dt_s))
    code, steps, x, u, phase, maxima, log, budget = fast.simulate_closed_loop(
        scenario.initial_vector(decision), np.zeros(M.U_SIZE), scenario.dt_s, n, 1, params, gnc, vehicle.bundle,
        scenario.limits(), 1, np.zeros(M.U_SIZE))
    return vehicle, decision, scenario, params, gnc, log


def _mach(vehicle, params, x, u):
    from nasp_drake.model.vehicle.bundle import new_aero_point
    env, loads = np.empty(M.E_SIZE), np.empty(M.L_SIZE)
    M.environment_kernel(x, params, env)
    M.vehicle_loads(x, u, env, params, vehicle.bundle, new_aero_point(), loads)
    return loads[M.L_MACH]


def _start_row(ascent, event):
    vehicle, decision, scenario, params, gnc, log = ascent
    xs, us = log[:, fast.LOG_X:fast.LOG_U], log[:, fast.LOG_U:fast.LOG_CMD]
    altitude = np.linalg.norm(xs[:, M.X_POSITION:M.X_POSITION + 3], axis=1) - params[M.P_R_EARTH]
    if event == "mach_0.9":
        mach = np.array([_mach(vehicle, params, x, u) for x, u in zip(xs[:4000], us[:4000])])
        k = int(np.argmax(mach > gnc[C.G_CANARD_MACH]))
    elif event == "pull_up":
        k = int(np.argmax(altitude >= gnc[C.G_H_PULL_UP]))
    else:
        k = int(np.argmax(altitude >= gnc[C.G_H_CUTOFF]))
    assert k > 0, f"the example ascent never reaches the {event} event"
    return max(k - SEGMENT_STEPS // 3, 0)


@pytest.mark.parametrize("event", ["mach_0.9", "pull_up", "cut_off"])
def test_drake_and_fast_path_agree_across_every_phase_change(ascent, event):
    vehicle, decision, scenario, params, gnc, log = ascent
    k = _start_row(ascent, event)
    t_start = log[k, fast.LOG_T]
    x0 = log[k, fast.LOG_X:fast.LOG_U].copy()
    u0 = log[k, fast.LOG_U:fast.LOG_CMD].copy()
    p = params.copy()
    p[M.P_EARTH_ANGLE_AT_T0] += p[M.P_OMEGA_EARTH] * t_start  # the Earth's orientation at the start instant
    code, steps, x, u, phase, maxima, seg, budget = fast.simulate_closed_loop(
        x0, u0, scenario.dt_s, SEGMENT_STEPS, 1, p, gnc, vehicle.bundle, scenario.limits(), 1, np.zeros(M.U_SIZE))
    assert steps == SEGMENT_STEPS

    d = build_ascent_diagram(vehicle, p, gnc)
    sim = FixedStepRK4Simulator(d.diagram, d.create_context(x0, u0), dt=scenario.dt_s, limits=scenario.limits(),
                                probe=d.probe, logger=d.log_row, log_every=1)
    result = sim.run(SEGMENT_STEPS * scenario.dt_s)
    assert result.steps == steps
    scale = np.maximum(np.abs(d.plant_state(sim.context)), 1.0)
    assert np.max(np.abs(d.plant_state(sim.context) - x) / scale) < 1e-12
    held = d.hold.get_output_port().Eval(d.hold.GetMyContextFromRoot(sim.context))
    assert np.max(np.abs(held - u)) < 1e-12
    # step by step, not only at the end
    drake_x = result.log[["mass_kg"]].to_numpy()[:, 0]
    assert np.max(np.abs(drake_x[1:] - seg[1:, fast.LOG_X + M.X_MASS])) < 1e-9 * drake_x[0]

    # the segment really covers the event it is named after
    phases = seg[:, fast.LOG_CMD + C.C_PHASE]
    if event == "mach_0.9":
        mach = [_mach(vehicle, p, r[fast.LOG_X:fast.LOG_U], r[fast.LOG_U:fast.LOG_CMD]) for r in seg]
        assert min(mach) <= gnc[C.G_CANARD_MACH] < max(mach)
        canard = seg[:, fast.LOG_U + M.U_CANARD]
        tvc = seg[:, fast.LOG_U + M.U_THRUST_ELEVATION]
        assert np.any(canard != 0.0) and np.all(canard[-10:] == 0.0)  # canard trim, then retracted
        assert np.any(np.diff(tvc[-20:]) != 0.0)  # thrust-vector trim active after the hand-over
        assert set(phases) == {C.PHASE_ASCENT}
    elif event == "pull_up":
        assert set(phases) == {C.PHASE_ASCENT, C.PHASE_PULL_UP}
    else:
        assert set(phases) == {C.PHASE_PULL_UP, C.PHASE_COAST}
        rcs = seg[phases == C.PHASE_COAST][:, fast.LOG_U + M.U_RCS_X:fast.LOG_U + M.U_RCS_Z + 1]
        assert np.any(rcs != 0.0)  # the RCS controls the attitude in the coast
        assert np.all(seg[phases == C.PHASE_COAST][:, fast.LOG_U + M.U_EQUIVALENCE_RATIO] == 0.0)
        assert not math.isnan(d.plant_state(sim.context)[M.X_MASS])
