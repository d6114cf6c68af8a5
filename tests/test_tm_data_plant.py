"""The plant on the digitized TM-102610 data: an open-loop glide from the take-off state."""

import math

import numpy as np
import pytest

from nasp_drake.gnc.decision import nominal_decision
from nasp_drake.simulation.builders import build_open_loop_diagram
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.rk4 import FixedStepRK4Simulator
from nasp_drake.outcome.termination import termination_limits
from nasp_drake.model.vehicle import model as M
from nasp_drake.model.vehicle.tables import TableError


@pytest.fixture(scope="module")
def vehicle():
    from nasp_drake.model.vehicle.data import load_vehicle
    try:
        return load_vehicle()
    except TableError as exc:  # the data issue is not finished on this checkout
        pytest.fail(f"the vehicle tables do not load: {exc}")


def test_open_loop_glide_from_take_off_has_lift_and_drag_of_the_right_sign_and_size(vehicle):
    x0 = AscentScenario().initial_vector(nominal_decision())
    params = vehicle.params(0.0)
    d = build_open_loop_diagram(vehicle, params, np.zeros(M.U_SIZE))  # engine off, surfaces neutral
    ctx = d.create_context(x0, np.zeros(M.U_SIZE))
    sim = FixedStepRK4Simulator(d.diagram, ctx, dt=0.1, limits=termination_limits(duration_max_s=np.inf),
                                probe=d.probe, logger=d.log_row, log_every=1)
    result = sim.run(0.1)
    loads = d.plant.GetOutputPort("loads").Eval(d.plant.GetMyContextFromRoot(ctx))
    alpha, q = loads[M.L_ALPHA], loads[M.L_DYNAMIC_PRESSURE]
    f = loads[M.L_F_AERO:M.L_F_AERO + 3]
    drag = -(math.cos(alpha) * f[0] + math.sin(alpha) * f[2])
    lift = -(-math.sin(alpha) * f[0] + math.cos(alpha) * f[2])
    weight = x0[M.X_MASS] * 9.80665
    # at Mach 0.5 and 5 deg the winged cone lifts a few tenths of its weight with an L/D of a few
    assert 0.1 * weight < lift < 1.0 * weight
    assert drag > 0.0 and 2.0 < lift / drag < 15.0
    assert q == pytest.approx(0.5 * 1.225 * 170.0 ** 2, rel=0.02)
    # without thrust it decelerates, and the coefficients are those of the tables at this condition
    assert result.log["velocity_ground_ms"].iloc[-1] < 170.0
    cl = vehicle.bank.lookup("CL_basic", loads[M.L_MACH], alpha)
    assert loads[M.L_COEFF + 2] == pytest.approx(cl + vehicle.bank.lookup("CL_elevon_left", loads[M.L_MACH], 0.0, alpha)
                                                 + vehicle.bank.lookup("CL_elevon_right", loads[M.L_MACH], 0.0, alpha)
                                                 + vehicle.bank.lookup("CL_canard", loads[M.L_MACH], 0.0, alpha), rel=1e-9)
