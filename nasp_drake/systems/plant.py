"""VehiclePlant: the 6-DoF winged-cone vehicle as a Drake LeafSystem over the model kernels."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem, ValueProducer

from ..model import budget as B
from ..model.flight_state import FC_SIZE, flight_condition
from ..model.vehicle import model as M
from ..model.vehicle.bundle import new_aero_point
from ..model.vehicle.data import VehicleData
from .compiled import entry_point

class VehiclePlant(LeafSystem):
    """Rigid-body winged-cone vehicle: 14 continuous states, eqs 3.28 and 3.32 (model.py).

    Input ports:
        ``actuators`` (9): [elevon left, elevon right, rudder, canard (rad), equivalence ratio,
        thrust elevation (rad), RCS moment coefficients x, y, z] (model.U_* layout), held by a
        zero-order hold upstream.
        ``environment`` (8): from EnvironmentSystem (model.E_* layout).
    Output ports:
        ``state`` (14): r_I [m], v_I [m/s], quaternion [w, x, y, z] of C_I_B, body rates [rad/s],
        mass [kg] (model.X_* layout); depends on the state only.
        ``flight_condition`` (18): altitude, radius, latitude, longitude, ground speed, inertial
        speed, flight-path angle, heading, angle of attack, sideslip, bank, north/east/down
        ground velocity (flight_state FS_* layout, SI, rad), then Mach, dynamic pressure [Pa],
        heat flux [W/m^2], axial acceleration [g0].
        ``loads`` (34): forces and moments in body axes and the flight loads (model.LOAD_NAMES).
        ``delta_v_budget_rates`` (10): rates [m/s^2] of the delta-V budget terms of thesis section 8.4
        (nasp_drake.model.budget.budget_rates, budget.BUDGET_NAMES order) implied by these loads; the ascent
        Diagram integrates them with a Drake Integrator, in the same RK4 stages as the plant.
    """

    def __init__(self, vehicle: VehicleData, params: np.ndarray):
        super().__init__()
        self._vehicle = vehicle
        self._params = np.asarray(params, dtype=float).copy()
        self._bundle = vehicle.bundle
        # scratch of the kernels (one call per evaluation, nothing allocated per call)
        self._point = new_aero_point()
        self._fc = np.empty(FC_SIZE)
        self.DeclareContinuousState(M.X_SIZE)
        self._actuator_port = self.DeclareVectorInputPort("actuators", M.U_SIZE)
        self._environment_port = self.DeclareVectorInputPort("environment", M.E_SIZE)
        # One Python call per change of state or inputs gives the loads, the derivative and the budget
        # rates: a cache entry holds the three, the derivative and the output ports read it.
        self._dynamics = self.DeclareCacheEntry(
            "dynamics [loads, state derivative, delta-V budget rates]",
            ValueProducer(allocate=lambda: AbstractValue.Make((np.zeros(M.L_SIZE), np.zeros(M.X_SIZE),
                                                               np.zeros(B.B_SIZE))),
                          calc=self._calc_dynamics),
            {self.xc_ticket(), self.all_input_ports_ticket()})
        x, u, e = np.zeros(M.X_SIZE), np.zeros(M.U_SIZE), np.zeros(M.E_SIZE)
        self._plant_derivatives = entry_point(M.plant_derivatives, x, u, e, self._params, self._bundle, self._point,
                                              np.zeros(M.L_SIZE), np.zeros(M.X_SIZE))
        self._budget_rates = entry_point(B.budget_rates, x, e, np.zeros(M.L_SIZE), float(self._params[M.P_OMEGA_EARTH]),
                                         np.zeros(B.B_SIZE))
        # the state port is Drake's own (no Python call per evaluation)
        self.DeclareStateOutputPort("state", ContinuousStateIndex(0))
        self._loads_port = self.DeclareVectorOutputPort("loads", M.L_SIZE, self._calc_loads,
                                                        prerequisites_of_calc={self._dynamics.ticket()})
        self.DeclareVectorOutputPort("delta_v_budget_rates", B.B_SIZE, self._calc_budget_rates,
                                     prerequisites_of_calc={self._dynamics.ticket()})
        self.DeclareVectorOutputPort("flight_condition", FC_SIZE, self._calc_flight_condition,
                                     prerequisites_of_calc={self.time_ticket(), self.xc_ticket(),
                                                            self.all_input_ports_ticket(), self._dynamics.ticket()})

    @property
    def params(self):
        return self._params

    def _calc_dynamics(self, context, value):
        loads, xdot, budget_rates = value.get_mutable_value()
        x, env = context.get_continuous_state_vector().CopyToVector(), self._environment_port.Eval(context)
        self._plant_derivatives(x, self._actuator_port.Eval(context), env, self._params, self._bundle, self._point,
                                loads, xdot)
        self._budget_rates(x, env, loads, self._params[M.P_OMEGA_EARTH], budget_rates)

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetFromVector(self._dynamics.Eval(context)[1])

    def _calc_loads(self, context, output: BasicVector):
        output.SetFromVector(self._dynamics.Eval(context)[0])

    def _calc_budget_rates(self, context, output: BasicVector):
        output.SetFromVector(self._dynamics.Eval(context)[2])

    def _calc_flight_condition(self, context, output: BasicVector):
        # the loads come from the (cached) dynamics: one evaluation serves all outputs (logging only)
        flight_condition(context.get_time(), context.get_continuous_state_vector().CopyToVector(),
                               self._environment_port.Eval(context), self._dynamics.Eval(context)[0], self._params,
                               self._fc)
        output.SetFromVector(self._fc)
