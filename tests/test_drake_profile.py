"""python -m nasp_drake.measure.drake_profile: the per-step breakdown of the Drake path adds up and counts real work."""

import json

import pytest

from nasp_drake.measure import drake_profile


def test_breakdown_of_a_short_ascent_adds_up(capsys):
    assert drake_profile.main(["--duration", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["steps"] == 30  # 3 s at the 0.1 s step
    parts = out["update_us"] + out["four_derivatives_us"] + out["probe_us"] + out["rk4_arithmetic_termination_loop_us"]
    assert parts == pytest.approx(out["us_per_step"], rel=1e-9)
    assert min(out["update_us"], out["four_derivatives_us"], out["probe_us"]) > 0.0
    # every step evaluates ports, calls the LeafSystems and their compiled kernels
    assert out["evaluations_per_step"] >= 1 and out["python_callbacks_per_step"] >= 4 and out["kernel_calls_per_step"] >= 5
    assert out["framework_floor_us_per_step"] > 0.0
    assert out["kernels_us_per_step"] == pytest.approx(out["real_min_us_per_step"] - out["framework_floor_us_per_step"])


def test_the_framework_floor_runs_the_same_diagram_with_no_kernel_at_all():
    """strip_kernels leaves the Diagram's Python work and removes every compiled call: the state does not
    move over 20 steps, and every kernel of the systems and the termination check were replaced."""
    import numpy as np

    from nasp_drake.measure.benchmarks import _example_decision
    from nasp_drake.simulation.builders import build_ascent_diagram
    from nasp_drake.simulation.scenario import AscentScenario
    from nasp_drake.simulation.rk4 import FixedStepRK4Simulator
    from nasp_drake.model.vehicle import model as M
    from nasp_drake.model.vehicle.data import load_vehicle
    from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR

    vehicle = load_vehicle(DEFAULT_TABLE_DIR)
    decision, scenario = _example_decision(), AscentScenario()
    x0 = scenario.initial_vector(decision)
    d = build_ascent_diagram(vehicle, vehicle.params(0.0), decision.gnc(scenario.settings))
    context = d.create_context(x0, np.zeros(M.U_SIZE))
    sim = FixedStepRK4Simulator(d.diagram, context, dt=scenario.dt_s, limits=scenario.limits(), probe=d.probe)
    replaced = drake_profile.strip_kernels(d.diagram, sim)
    kernels = sorted(r.split("(")[1].rstrip(")") for r in replaced)
    assert kernels == sorted(["plant_derivatives", "budget_rates", "environment_kernel", "phase_for", "phase_switch_share",
                              "blend_next_phase", "stage_throttle",
                              "stage_trim", "stage_attitude_guidance", "stage_attitude_control", "termination_code"])
    run = sim.run(2.0)
    assert run.steps == 20 and run.reason == "duration_reached"
    np.testing.assert_array_equal(d.plant_state(context), x0)


def test_a_non_positive_duration_is_refused(capsys):
    with pytest.raises(SystemExit) as exit_info:
        drake_profile.main(["--duration", "0"])
    assert exit_info.value.code == 2 and "--duration must be a positive" in capsys.readouterr().err
