"""The closed-loop Diagram (plant, G&C stages, hold) against the fused fast path, on synthetic data."""

import numpy as np

from nasp_drake.gnc.decision import launch_heading, nominal_decision
from nasp_drake.model.flight_state import InitialConditions, initial_state
from nasp_drake.simulation import fast
from nasp_drake.simulation.builders import build_ascent_diagram
from nasp_drake.simulation.rk4 import FixedStepRK4Simulator
from nasp_drake.outcome.termination import termination_limits
from synthetic import synthetic_vehicle

VEHICLE = synthetic_vehicle()


def take_off_state(decision):
    s = initial_state(InitialConditions(heading=launch_heading(decision)))
    return np.concatenate([s.position_I, s.velocity_I, s.quaternion_I_B, s.body_rate_B, [136079.0]])


def test_diagram_and_fast_path_fly_the_same_closed_loop_ascent():
    params = VEHICLE.params(0.0)
    for decision in (nominal_decision(), nominal_decision(lateral=True, delta_i0_deg=10.0)):
        gnc = decision.gnc()
        x0 = take_off_state(decision)
        d = build_ascent_diagram(VEHICLE, params, gnc)
        sim = FixedStepRK4Simulator(d.diagram, d.create_context(x0, np.zeros(9)), dt=0.1, limits=termination_limits(),
                                    probe=d.probe, logger=d.log_row, log_every=50)
        result = sim.run(20.0)
        code, steps, x, u, phase, maxima, log, budget = fast.simulate_closed_loop(
            x0, np.zeros(9), 0.1, 200, 1, params, gnc, VEHICLE.bundle, termination_limits(), 50, np.zeros(9))
        assert result.steps == steps
        scale = np.maximum(np.abs(d.plant_state(sim.context)), 1.0)
        assert np.max(np.abs(x - d.plant_state(sim.context)) / scale) < 1e-9
        held = d.hold.get_output_port().Eval(d.hold.GetMyContextFromRoot(sim.context))
        assert np.allclose(held, u, rtol=1e-9, atol=1e-12)
        # the loop is closed: the engine is throttled and the flight-path angle follows its reference
        assert u[4] > 0.0
        last = result.log.iloc[-1]
        assert abs(last["flight_path_angle_deg"] - last["gamma_ref_deg"]) < 2.0
        if decision.lateral:
            # the heading guidance banks towards its reference (positive bank turns right, raising the
            # heading) and keeps the heading on it
            error = last["heading_ref_deg"] - last["heading_deg"]
            assert np.sign(last["bank_cmd_deg"]) == np.sign(error) != 0.0
            assert abs(error) < 0.05
        else:
            assert last["bank_cmd_deg"] == 0.0
