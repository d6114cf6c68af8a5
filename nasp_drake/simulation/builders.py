"""Builders of the plant Diagram: environment, vehicle plant and the zero-order hold on its actuators."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Integrator, ZeroOrderHold

from ..model import budget as B
from ..systems.environment import EnvironmentSystem
from ..systems.plant import VehiclePlant
from ..model.vehicle import model as M
from .trajectory import command_columns, trajectory_row

#: period of the guidance, control and trim updates and of the actuator hold [s] (thesis 7.2.3)
GNC_PERIOD_S = 0.1


class PlantDiagram:
    """A built Diagram with its named subsystems and helpers to read it."""

    def __init__(self, diagram, plant, environment, hold):
        self.diagram = diagram
        self.plant = plant
        self.environment = environment
        self.hold = hold
        self._environment_out = environment.GetOutputPort("environment")
        self._loads_out = plant.GetOutputPort("loads")
        self._subcontexts = (None, None, None)  # (root, environment's, plant's) of the last probed context

    def create_context(self, initial_state: np.ndarray, initial_actuators: np.ndarray | None = None):
        context = self.diagram.CreateDefaultContext()
        # the plant's 14 states (other continuous states, such as the delta-V budget, start at zero)
        self.plant.GetMyMutableContextFromRoot(context).SetContinuousState(np.asarray(initial_state, dtype=float))
        if initial_actuators is not None:
            hold_context = self.hold.GetMyMutableContextFromRoot(context)
            hold_context.SetDiscreteState(np.asarray(initial_actuators, dtype=float))
        return context

    def new_maxima_monitor(self):
        """(monitor, maxima): the monitor keeps max dynamic pressure [Pa], heat flux [W/m^2], |axial load| [g0]."""
        maxima = np.zeros(3)

        def monitor(context):
            loads = self.plant.GetOutputPort("loads").Eval(self.plant.GetMyContextFromRoot(context))
            maxima[0] = max(maxima[0], loads[M.L_DYNAMIC_PRESSURE])
            maxima[1] = max(maxima[1], loads[M.L_HEAT_FLUX])
            maxima[2] = max(maxima[2], abs(loads[M.L_AXIAL_LOAD]))

        return monitor, maxima

    def probe(self, context):
        """(altitude, alpha) for the termination kernel, from the same kernels as the fast path."""
        root, environment_context, plant_context = self._subcontexts
        if root is not context:  # called after every step with the simulator's context: look its parts up once
            environment_context = self.environment.GetMyContextFromRoot(context)
            plant_context = self.plant.GetMyContextFromRoot(context)
            self._subcontexts = (context, environment_context, plant_context)
        return (self._environment_out.Eval(environment_context)[M.E_ALTITUDE],
                self._loads_out.Eval(plant_context)[M.L_ALPHA])

    def log_row(self, context) -> dict:
        plant_context = self.plant.GetMyContextFromRoot(context)
        state = self.plant.GetOutputPort("state").Eval(plant_context)
        fc = self.plant.GetOutputPort("flight_condition").Eval(plant_context)
        actuators = self.plant.GetInputPort("actuators").Eval(plant_context)
        return trajectory_row(context.get_time(), state, fc, actuators, self.plant.params[M.P_MU])


def connect_plant(builder, vehicle, params, period=GNC_PERIOD_S, actuator_bias=None):
    """Add environment, plant and actuator hold to ``builder``; returns (plant, environment, hold).

    A non-zero ``actuator_bias`` (9) is added between the hold and the plant (an actuator that
    does not do what it is told; the G&C keeps reading its own held commands).
    """
    plant = builder.AddNamedSystem("vehicle_plant", VehiclePlant(vehicle, params))
    environment = builder.AddNamedSystem("environment", EnvironmentSystem(params))
    hold = builder.AddNamedSystem("actuator_hold", ZeroOrderHold(period, M.U_SIZE))
    builder.Connect(plant.GetOutputPort("state"), environment.GetInputPort("state"))
    builder.Connect(environment.GetOutputPort("environment"), plant.GetInputPort("environment"))
    if actuator_bias is not None and np.any(np.asarray(actuator_bias) != 0.0):
        from pydrake.systems.primitives import Adder
        bias = builder.AddNamedSystem("actuator_bias", ConstantVectorSource(np.asarray(actuator_bias, dtype=float)))
        adder = builder.AddNamedSystem("biased_actuators", Adder(2, M.U_SIZE))
        builder.Connect(hold.get_output_port(), adder.get_input_port(0))
        builder.Connect(bias.get_output_port(), adder.get_input_port(1))
        builder.Connect(adder.get_output_port(), plant.GetInputPort("actuators"))
    else:
        builder.Connect(hold.get_output_port(), plant.GetInputPort("actuators"))
    return plant, environment, hold


def build_open_loop_diagram(vehicle, params, actuators, period=GNC_PERIOD_S) -> PlantDiagram:
    """Plant driven by constant actuator commands through the hold (coast and open-loop scenarios)."""
    builder = DiagramBuilder()
    plant, environment, hold = connect_plant(builder, vehicle, params, period)
    source = builder.AddNamedSystem("actuator_commands", ConstantVectorSource(np.asarray(actuators, dtype=float)))
    builder.Connect(source.get_output_port(), hold.get_input_port())
    diagram = builder.Build()
    diagram.set_name("nasp_open_loop")
    return PlantDiagram(diagram, plant, environment, hold)


class AscentDiagram(PlantDiagram):
    """The closed-loop ascent Diagram: plant, environment, phase manager, the four G&C systems, hold."""

    def __init__(self, diagram, plant, environment, hold, phase, stages, budget=None):
        super().__init__(diagram, plant, environment, hold)
        self.phase = phase
        self.stages = stages
        self.budget = budget

    def plant_state(self, context) -> np.ndarray:
        """The plant's 14 states (model.X_* layout) in ``context``."""
        return self.plant.GetMyContextFromRoot(context).get_continuous_state_vector().CopyToVector()

    def budget_integrals(self, context) -> np.ndarray:
        """The delta-V budget integrals (budget.B_* layout) in ``context``."""
        return self.budget.get_output_port().Eval(self.budget.GetMyContextFromRoot(context))

    def log_row(self, context) -> dict:
        row = super().log_row(context)
        last = self.stages[-1]
        cmd = last.GetOutputPort("commands_out").Eval(last.GetMyContextFromRoot(context))
        row.update(command_columns(cmd))
        if self.budget is not None:
            from ..model.budget import BUDGET_NAMES
            row.update(zip(BUDGET_NAMES, map(float, self.budget_integrals(context))))
        return row


def build_ascent_diagram(vehicle, params, gnc, period=GNC_PERIOD_S, actuator_bias=None) -> AscentDiagram:
    """Plant and environment with the G&C chain of thesis Fig 7.5 closing the loop through the hold."""
    from ..systems.gnc import STAGES, PhaseManager

    builder = DiagramBuilder()
    plant, environment, hold = connect_plant(builder, vehicle, params, period, actuator_bias)
    phase = builder.AddNamedSystem("phase_manager", PhaseManager(params, gnc, period))
    builder.Connect(plant.GetOutputPort("state"), phase.GetInputPort("state"))
    stages = []
    for cls in STAGES:
        name = "".join("_" + ch.lower() if ch.isupper() else ch for ch in cls.__name__).lstrip("_")
        stage = builder.AddNamedSystem(name, cls(vehicle, params, gnc))
        builder.Connect(plant.GetOutputPort("state"), stage.GetInputPort("state"))
        builder.Connect(phase.GetOutputPort("phase"), stage.GetInputPort("phase"))
        if stages:  # the typed signals of the stage before
            builder.Connect(stages[-1].GetOutputPort("signals"), stage.GetInputPort("signals_in"))
        else:  # the chain starts from the held commands of the last update (the INDI u0)
            builder.Connect(hold.get_output_port(), stage.GetInputPort("held_actuators"))
        stages.append(stage)
    # the last stage starts the next phase's chain from the held commands too where it blends it in (law 16)
    builder.Connect(hold.get_output_port(), stages[-1].GetInputPort("held_actuators"))
    builder.Connect(stages[-1].GetOutputPort("actuators_out"), hold.get_input_port())
    # the delta-V budget (thesis section 8.4): Drake's own Integrator of the plant's budget rates, so our RK4
    # advances it in the same stages and with the same weights as the plant's states (and as the fast path)
    budget = builder.AddNamedSystem("delta_v_budget", Integrator(B.B_SIZE))
    builder.Connect(plant.GetOutputPort("delta_v_budget_rates"), budget.get_input_port())
    diagram = builder.Build()
    diagram.set_name("nasp_ascent")
    return AscentDiagram(diagram, plant, environment, hold, phase, stages, budget)
