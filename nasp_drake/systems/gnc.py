"""Guidance, trim and attitude-control LeafSystems: thin adapters over the stage kernels of gnc.chain.

The stages pass one typed value along the chain, :class:`GncSignals` (the actuator commands as set so
far and the guidance commands, each slot by name). Every stage system has the ports

    inputs:  ``state`` (14, plant state), ``phase`` (1, layout.PHASE_*), and ``signals_in``
             (GncSignals from the stage before; the first stage, ThrottleGuidance, reads instead
             ``held_actuators`` (9): the held commands of the last update, the INDI u0, with no
             guidance commands yet)
    outputs: ``signals`` (GncSignals after this stage), and its two vectors ``actuators_out`` (9,
             model.U_* layout; the last stage's feeds the actuator hold) and ``commands_out``
             (layout.C_SIZE: phase, gamma_ref, heading_ref, alpha_cmd, bank_cmd, beta_cmd,
             p/q/r_cmd, speed_max, nu_V, gammadot0, chidot0, elevon_trim; SI, rad)

and direct feedthrough: its outputs are computed at each update instant from the inputs, in the
order of thesis Fig 7.5 (throttle, trim, alpha and bank, then rates and surfaces in one system). Only
:class:`PhaseManager` and the actuator hold keep state, updated at the 0.1 s events.

Speed: the stage kernel runs in the calculation of ``signals`` itself (one Python call per stage and
update instant, reading three ports), and the next stage reads that value without a copy; the
vector outputs are views evaluated only by whoever is connected to them.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from ..gnc import chain
from ..gnc import layout as C
from ..model.vehicle import model as M
from ..model.vehicle.data import VehicleData
from .compiled import entry_point


def _slot_names(module, prefix, size_name):
    """{lower-case slot name: index} of the ``prefix``* index constants of ``module`` (the layout's names)."""
    size = getattr(module, size_name)
    return {name[len(prefix):].lower(): getattr(module, name) for name in vars(module)
            if name.startswith(prefix) and name != size_name and isinstance(getattr(module, name), int)
            and 0 <= getattr(module, name) < size}


class GncSignals:
    """The value of the typed ports between the G&C stages.

    ``actuators`` (model.U_SIZE): elevon left/right, rudder, canard [rad], equivalence ratio [-],
    thrust elevation [rad], RCS moment coefficients x/y/z, as set by the stages so far.
    ``commands`` (layout.C_SIZE): the guidance commands and diagnostics (SI, rad), layout.C_* slots.

    Every slot is also an attribute named after its layout constant: ``signals.alpha_cmd``
    (layout.C_ALPHA_CMD), ``signals.equivalence_ratio`` (model.U_EQUIVALENCE_RATIO), ...
    """

    __slots__ = ("actuators", "commands")
    ACTUATOR_SLOTS = _slot_names(M, "U_", "U_SIZE")
    COMMAND_SLOTS = _slot_names(C, "C_", "C_SIZE")

    def __init__(self, actuators=None, commands=None):
        self.actuators = np.zeros(M.U_SIZE) if actuators is None else np.array(actuators, dtype=float)
        self.commands = np.zeros(C.C_SIZE) if commands is None else np.array(commands, dtype=float)
        if self.actuators.shape != (M.U_SIZE,) or self.commands.shape != (C.C_SIZE,):
            raise ValueError(f"GncSignals takes {M.U_SIZE} actuators and {C.C_SIZE} commands, got "
                             f"{self.actuators.shape} and {self.commands.shape}")

    def __getattr__(self, name):
        if name in GncSignals.ACTUATOR_SLOTS:
            return float(self.actuators[GncSignals.ACTUATOR_SLOTS[name]])
        if name in GncSignals.COMMAND_SLOTS:
            return float(self.commands[GncSignals.COMMAND_SLOTS[name]])
        raise AttributeError(f"GncSignals has no slot {name!r}; actuator slots: {sorted(GncSignals.ACTUATOR_SLOTS)}, "
                             f"command slots: {sorted(GncSignals.COMMAND_SLOTS)}")

    def __repr__(self):
        return f"GncSignals(actuators={self.actuators.tolist()}, commands={self.commands.tolist()})"


class PhaseManager(LeafSystem):
    """Latched ascent phase (ascent -> pull-up -> coast, thesis Fig 6.9).

    Input ``state`` (14); output ``phase`` (1): the stored phase advanced by the current altitude;
    the stored phase is updated every ``period`` seconds.
    """

    def __init__(self, params, gnc, period):
        super().__init__()
        self._params = np.asarray(params, dtype=float).copy()
        self._gnc = np.asarray(gnc, dtype=float).copy()
        if self._gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST and self._gnc[C.G_PULL_UP_RULE] == C.RULE_ENERGY:
            raise NotImplementedError("pull_up_rule 'energy' (robust law 14) runs on the fast path only "
                                      "(simulation.evaluate); the Drake Diagram flies the speed gate")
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
    #: the first stage of the chain reads the held actuator vector instead of a stage's signals
    _reads_held_actuators = False
    #: the last stage blends in the next phase's chain where its switch falls inside the coming period (law 16)
    _blends_pull_up = False

    def __init__(self, vehicle: VehicleData, params, gnc):
        super().__init__()
        self._params = np.asarray(params, dtype=float).copy()
        self._gnc = np.asarray(gnc, dtype=float).copy()
        self._bundle = vehicle.bundle
        self._evaluation = chain.new_evaluation()
        self._state = self.DeclareVectorInputPort("state", M.X_SIZE)
        self._phase = self.DeclareVectorInputPort("phase", 1)
        if self._reads_held_actuators:
            self._held = self.DeclareVectorInputPort("held_actuators", M.U_SIZE)
            self._no_commands = np.zeros(C.C_SIZE)
        else:
            self._signals_in = self.DeclareAbstractInputPort("signals_in", AbstractValue.Make(GncSignals()))
        u, c = np.zeros(M.U_SIZE), np.zeros(C.C_SIZE)
        if self._blends_pull_up:
            self._held = self.DeclareVectorInputPort("held_actuators", M.U_SIZE)
            self._share = entry_point(chain.phase_switch_share, 0.0, np.zeros(M.X_SIZE), u, 0, self._params, self._gnc,
                                      self._bundle, self._evaluation)
            self._blend = entry_point(chain.blend_next_phase, 0.0, np.zeros(M.X_SIZE), u, 0.5, 0, self._params,
                                      self._gnc, self._bundle, self._evaluation, u)
        self._stage = entry_point(type(self)._kernel, 0.0, np.zeros(M.X_SIZE), u, c, 0, self._params, self._gnc,
                                  self._bundle, self._evaluation, u, c)
        self._signals = self.DeclareAbstractOutputPort(
            "signals", lambda: AbstractValue.Make(GncSignals()), self._calc_signals,
            prerequisites_of_calc={self.time_ticket(), self.all_input_ports_ticket()})
        self.DeclareVectorOutputPort("actuators_out", M.U_SIZE, self._calc_actuators,
                                     prerequisites_of_calc={self._signals.cache_entry().ticket()})
        self.DeclareVectorOutputPort("commands_out", C.C_SIZE, self._calc_commands,
                                     prerequisites_of_calc={self._signals.cache_entry().ticket()})

    def _calc_signals(self, context, value):
        out = value.get_mutable_value()
        if self._reads_held_actuators:
            u_in, cmd_in = self._held.Eval(context), self._no_commands
        else:
            signals_in = self._signals_in.Eval(context)
            u_in, cmd_in = signals_in.actuators, signals_in.commands
        x, phase = self._state.Eval(context), int(self._phase.Eval(context)[0])
        self._stage(context.get_time(), x, u_in, cmd_in, phase, self._params, self._gnc, self._bundle,
                    self._evaluation, out.actuators, out.commands)
        if self._blends_pull_up:
            held = self._held.Eval(context)
            share = self._share(context.get_time(), x, held, phase, self._params, self._gnc, self._bundle,
                                self._evaluation)
            if share > 0.0:
                self._blend(context.get_time(), x, held, share, phase, self._params, self._gnc, self._bundle,
                            self._evaluation, out.actuators)

    def _calc_actuators(self, context, output: BasicVector):
        output.SetFromVector(self._signals.Eval(context).actuators)

    def _calc_commands(self, context, output: BasicVector):
        output.SetFromVector(self._signals.Eval(context).commands)


class ThrottleGuidance(_GncStage):
    """Equivalence ratio by INDI within the speed limits of q, heat flux and axial load (eqs 6.9-6.22a)."""
    _kernel = staticmethod(chain.stage_throttle)
    _reads_held_actuators = True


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
    _blends_pull_up = True


STAGES = (ThrottleGuidance, TrimControl, AttitudeGuidance, AttitudeControl)
