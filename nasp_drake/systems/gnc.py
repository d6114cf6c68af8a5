"""Guidance, trim and attitude-control LeafSystems: thin adapters over the stage kernels of gnc.chain.

Every stage system has the same ports:

    inputs:  ``state`` (14, plant state), ``phase`` (1, layout.PHASE_*), ``actuators_in`` (9, the
             actuator vector as left by the previous stage; the first stage reads the held
             commands of the last update, the INDI u0), ``commands_in`` (layout.C_SIZE)
    outputs: ``actuators_out`` (9), ``commands_out`` (layout.C_SIZE: phase, gamma_ref, heading_ref,
             alpha_cmd, bank_cmd, beta_cmd, p/q/r_cmd, speed_max, nu_V, gammadot0, chidot0; SI, rad)

and direct feedthrough: its outputs are computed at each update instant from the inputs, in the
order of thesis Fig 7.5 (throttle, trim, alpha and bank, then rates and surfaces in one system). Only
:class:`PhaseManager` and the actuator hold keep state, updated at the 0.1 s events.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from ..gnc import chain
from ..gnc import layout as C
from ..vehicle import model as M
from ..vehicle.data import VehicleData
from .compiled import entry_point


class PhaseManager(LeafSystem):
    """Latched ascent phase (ascent -> pull-up -> coast, thesis Fig 6.9).

    Input ``state`` (14); output ``phase`` (1): the stored phase advanced by the current altitude;
    the stored phase is updated every ``period`` seconds.
    """

    def __init__(self, params, gnc, period):
        super().__init__()
        self._params = np.asarray(params, dtype=float).copy()
        self._gnc = np.asarray(gnc, dtype=float).copy()
        self._state_port = self.DeclareVectorInputPort("state", M.X_SIZE)
        self._phase_state = self.DeclareDiscreteState(1)
        self._phase_for = entry_point(chain.phase_for, 0, 0.0, self._gnc, 0.0)
        self._phase_port = self.DeclareVectorOutputPort("phase", 1, self._calc_phase,
                                     prerequisites_of_calc={self.xd_ticket(), self.all_input_ports_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _phase(self, context):
        x = self._state_port.Eval(context)
        r0, r1, r2 = x[M.X_POSITION], x[M.X_POSITION + 1], x[M.X_POSITION + 2]
        altitude = np.sqrt(r0 ** 2 + r1 ** 2 + r2 ** 2) - self._params[M.P_R_EARTH]
        stored = int(context.get_discrete_state(self._phase_state).get_value()[0])
        speed = np.sqrt(x[M.X_VELOCITY] ** 2 + x[M.X_VELOCITY + 1] ** 2 + x[M.X_VELOCITY + 2] ** 2)
        return self._phase_for(stored, float(altitude), self._gnc, float(speed))

    def _calc_phase(self, context, output: BasicVector):
        output.SetAtIndex(0, float(self._phase(context)))

    def _update(self, context, discrete_state):
        # the phase output at the update instant (cached: the G&C chain has just read it)
        discrete_state.get_mutable_vector(self._phase_state).SetAtIndex(0, self._phase_port.Eval(context)[0])


class _GncStage(LeafSystem):
    _kernel = None

    def __init__(self, vehicle: VehicleData, params, gnc):
        super().__init__()
        self._params = np.asarray(params, dtype=float).copy()
        self._gnc = np.asarray(gnc, dtype=float).copy()
        self._bundle = vehicle.bundle
        self._evaluation = chain.new_evaluation()
        self._state = self.DeclareVectorInputPort("state", M.X_SIZE)
        self._phase = self.DeclareVectorInputPort("phase", 1)
        self._u_in = self.DeclareVectorInputPort("actuators_in", M.U_SIZE)
        self._cmd_in = self.DeclareVectorInputPort("commands_in", C.C_SIZE)
        # both outputs come from one kernel call per context change: a cache entry holds (u_out, cmd_out),
        # which the kernel writes in place
        self._result = self.DeclareCacheEntry(
            "stage result (actuators_out, commands_out)",
            ValueProducer(allocate=lambda: AbstractValue.Make((np.zeros(M.U_SIZE), np.zeros(C.C_SIZE))),
                          calc=self._calc_result),
            {self.time_ticket(), self.all_input_ports_ticket()})
        u, c = np.zeros(M.U_SIZE), np.zeros(C.C_SIZE)
        self._stage = entry_point(type(self)._kernel, 0.0, np.zeros(M.X_SIZE), u, c, 0, self._params, self._gnc,
                                  self._bundle, self._evaluation, u, c)
        self.DeclareVectorOutputPort("actuators_out", M.U_SIZE, self._calc_actuators,
                                     prerequisites_of_calc={self._result.ticket()})
        self.DeclareVectorOutputPort("commands_out", C.C_SIZE, self._calc_commands,
                                     prerequisites_of_calc={self._result.ticket()})

    def _calc_result(self, context, value):
        u_out, cmd_out = value.get_mutable_value()
        self._stage(context.get_time(), self._state.Eval(context), self._u_in.Eval(context), self._cmd_in.Eval(context),
                    int(self._phase.Eval(context)[0]), self._params, self._gnc, self._bundle, self._evaluation,
                    u_out, cmd_out)

    def _calc_actuators(self, context, output: BasicVector):
        output.SetFromVector(self._result.Eval(context)[0])

    def _calc_commands(self, context, output: BasicVector):
        output.SetFromVector(self._result.Eval(context)[1])


class ThrottleGuidance(_GncStage):
    """Equivalence ratio by INDI within the speed limits of q, heat flux and axial load (eqs 6.9-6.22a)."""
    _kernel = staticmethod(chain.stage_throttle)


class TrimControl(_GncStage):
    """Canard (below Mach 0.9) or thrust-vector trim of the natural pitching moment (eqs 6.35-6.42)."""
    _kernel = staticmethod(chain.stage_trim)


class AttitudeGuidance(_GncStage):
    """Commanded angle of attack (INDI or pull-up reference), bank (NDI, eq 6.48) and sideslip."""
    _kernel = staticmethod(chain.stage_attitude_guidance)


class AttitudeControl(_GncStage):
    """Body rates by NDI (eqs 6.23-6.27), then elevons and rudder by INDI (eqs 6.28-6.34, 6.43) or RCS moment
    coefficients in the coast (6.44-6.46), on one evaluation of the model (the design card's attitude control)."""
    _kernel = staticmethod(chain.stage_attitude_control)


STAGES = (ThrottleGuidance, TrimControl, AttitudeGuidance, AttitudeControl)
