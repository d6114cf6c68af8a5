"""The one scenario runner: an ascent on either simulation path, the same result either way.

    from nasp_drake.simulation.runner import simulate
    result = simulate(AscentScenario(), decision, path="drake")   # or path="fast"

``path="drake"`` builds the closed-loop Drake Diagram (:func:`simulation.builders.build_ascent_diagram`)
and runs it with our fixed-step RK4 (:class:`simulation.rk4.FixedStepRK4Simulator`);
``path="fast"`` runs the fused compiled loop (:func:`simulation.evaluate.evaluate`). Both return an
:class:`~nasp_drake.simulation.evaluate.AscentResult` (termination, objectives after the
circularisation, maxima of the constrained quantities) with the trajectory DataFrame (columns of
:mod:`simulation.trajectory` plus phase, gamma_ref_deg, heading_ref_deg, alpha_cmd_deg,
bank_cmd_deg) when ``trajectory=True``.

:func:`simulate_plant_check` runs the two open-loop plant checks (a coast in a circular orbit, an
unpowered glide from the launch state) through the plant Diagram.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..gnc.decision import Decision
from ..model.mission import MISSION, mass_preset
from .scenario import AscentResult, AscentScenario, _result
from .evaluate import evaluate
from ..outcome.termination import REASONS, RUNNING, termination_limits

PATHS = ("drake", "fast")
PLANT_CHECKS = ("coast", "open-loop")
_CODES = {reason: code for code, reason in REASONS.items()}


def scenario_with_masses(preset: str, **fields) -> AscentScenario:
    """An AscentScenario with the take-off and empty mass of the named preset (nasp_drake.model.mission)."""
    masses = mass_preset(preset)
    return AscentScenario(take_off_mass_kg=masses.take_off_mass_kg, empty_mass_kg=masses.empty_mass_kg, **fields)


def simulate(scenario: AscentScenario, decision: Decision, *, path: str = "fast", vehicle=None, table_dir=None,
             trajectory: bool = True, log_every: int = 10, progress=None) -> AscentResult:
    """One ascent of ``decision`` in ``scenario`` on the given path; ``vehicle`` defaults to the tables of
    ``table_dir`` (default: nasp_drake.model.vehicle.tables.default_table_dir()).

    ``log_every``: one trajectory row every N RK4 steps (and the last step). ``progress(done, total)``
    is called after every step of the Drake path.
    """
    if path not in PATHS:
        raise ValueError(f"unknown simulation path {path!r}; accepted: {', '.join(PATHS)}")
    if not isinstance(decision, Decision):
        raise TypeError(f"decision must be a nasp_drake.gnc.decision.Decision, got {type(decision).__name__}")
    if int(log_every) != log_every or log_every < 1:
        raise ValueError(f"log_every must be a positive whole number of steps, got {log_every!r}")
    vehicle = vehicle if vehicle is not None else load_tables(table_dir)
    if path == "fast":
        return evaluate(decision, scenario, vehicle, trajectory=trajectory, log_every=int(log_every))
    return _simulate_drake(scenario, decision, vehicle, trajectory, int(log_every), progress)


def _simulate_drake(scenario, decision, vehicle, trajectory, log_every, progress) -> AscentResult:
    import pandas as pd

    from .builders import build_ascent_diagram

    params = scenario.params(vehicle, decision)
    diagram = build_ascent_diagram(vehicle, params, decision.gnc(scenario.settings),
                                   actuator_bias=np.asarray(scenario.actuator_bias, dtype=float))
    x0 = scenario.initial_vector(decision)
    context = diagram.create_context(x0, np.zeros(len(scenario.actuator_bias)))
    monitor, maxima = diagram.new_maxima_monitor()
    log = _UpdateInstantLog(diagram) if trajectory else None
    sim = _RK4WithUpdateHook(diagram.diagram, context, dt=scenario.dt_s, limits=scenario.limits(),
                             probe=diagram.probe, logger=log, log_every=log_every, monitor=monitor, on_update=log)
    run = sim.run(scenario.duration_s, progress=progress)
    code = _CODES.get(run.reason, RUNNING)  # "duration_reached" is no termination condition: RUNNING
    df = pd.DataFrame(run.log) if trajectory else None
    # the Diagram's continuous state also holds the delta-V budget: the plant's 14 states by name
    return _result(decision, scenario, code, run.steps, diagram.plant_state(context), maxima, df,
                   budget=diagram.budget_integrals(context), x0=x0)


def _rk4_class():
    from .rk4 import FixedStepRK4Simulator

    class RK4WithUpdateHook(FixedStepRK4Simulator):
        """Our RK4 simulator, calling ``on_update(context, before)`` around each discrete update."""

        def __init__(self, *args, on_update=None, **kwargs):
            super().__init__(*args, **kwargs)
            self.on_update = on_update

        def apply_discrete_updates(self):
            if self.on_update is not None:
                self.on_update(self.context, before=True)
            super().apply_discrete_updates()
            if self.on_update is not None:
                self.on_update(self.context, before=False)

    return RK4WithUpdateHook


def _RK4WithUpdateHook(*args, **kwargs):
    return _rk4_class()(*args, **kwargs)


class _UpdateInstantLog:
    """Trajectory rows of the Drake path in the fast path's convention (simulation.fast.simulate_closed_loop).

    A row at time t holds the state at t, the actuators held over the step that ended at t and the
    commands computed at that step's update instant; the first row (t = 0) holds the actuators and
    commands of the first update. (The Diagram's own ``log_row`` reads the G&C outputs at the row's
    state, i.e. the commands the *next* update would compute.)
    """

    def __init__(self, diagram):
        self.diagram = diagram
        self.commands = None
        self.first_row = None
        self.updates = 0

    def _commands(self, context) -> dict:
        from .trajectory import command_columns

        last = self.diagram.stages[-1]
        return command_columns(last.GetOutputPort("commands_out").Eval(last.GetMyContextFromRoot(context)))

    def __call__(self, context, before=None):
        if before is None:  # a log row
            row = self.diagram.log_row(context)
            if self.updates == 0:
                self.first_row = row  # completed after the first update
            else:
                row.update(self.commands)
            return row
        if before:
            self.commands = self._commands(context)
        else:
            if self.updates == 0 and self.first_row is not None:
                self.first_row.update(self.diagram.log_row(context))
                self.first_row.update(self.commands)
            self.updates += 1
        return None


def load_tables(table_dir=None):
    """The vehicle of ``table_dir`` (default: the discovered tables); a missing folder is a one-line TableError."""
    from ..model.vehicle.data import load_vehicle
    from ..model.vehicle.tables import default_table_dir, require_table_dir

    return load_vehicle(require_table_dir(default_table_dir() if table_dir is None else table_dir))


@dataclass(frozen=True)
class PlantCheck:
    """An open-loop plant check (SI units, radians): the plant Diagram under constant actuator commands."""

    name: str  # "coast": circular orbit, engine off; "open-loop": unpowered glide from the launch state
    duration_s: float  # [s] simulated time
    dt_s: float = 0.1  # [s] RK4 step
    launch_time_s: float = 0.0  # [s] t0: Earth rotation angle at launch = omega_E t0
    coast_altitude_m: float = 400.0e3  # [m] circular coast orbit altitude (coast only)
    coast_inclination_rad: float = MISSION.target.inclination_rad  # [rad] (coast only)
    take_off_mass_kg: float = MISSION.masses.take_off_mass_kg  # [kg] glide mass (open-loop)
    empty_mass_kg: float = MISSION.masses.empty_mass_kg  # [kg] coast mass (the vehicle without propellant)

    def __post_init__(self):
        if self.name not in PLANT_CHECKS:
            raise ValueError(f"unknown plant check {self.name!r}; accepted: {', '.join(PLANT_CHECKS)}")

    def initial_vector(self) -> np.ndarray:
        """14-element initial state."""
        from ..model.environment.earth import MU_EARTH, R_EARTH_MEAN
        from ..model.flight_state import InitialConditions, initial_state, plant_state_vector
        from ..model.frames import quaternion_from_matrix
        from ..model.orbit import kepler_to_cartesian_kernel

        if self.name == "coast":
            r, v = kepler_to_cartesian_kernel(R_EARTH_MEAN + self.coast_altitude_m, 0.0, self.coast_inclination_rad,
                                              0.0, 0.0, 0.0, MU_EARTH)
            # body axes along the velocity, z towards the Earth; at rest in inertial space
            x_b = v / np.linalg.norm(v)
            z_b = -r / np.linalg.norm(r)
            z_b = z_b - x_b * (z_b @ x_b)
            z_b /= np.linalg.norm(z_b)
            q = quaternion_from_matrix(np.column_stack([x_b, np.cross(z_b, x_b), z_b]))
            return plant_state_vector(r, v, q, np.zeros(3), self.empty_mass_kg)
        s = initial_state(InitialConditions(launch_time=self.launch_time_s))
        return s.state_vector(self.take_off_mass_kg)

    def limits(self) -> np.ndarray:
        if self.name == "coast":
            return termination_limits(altitude_max_m=np.inf, mass_min_kg=0.0, duration_max_s=np.inf,
                                      alpha_min_rad=-np.inf, alpha_max_rad=np.inf)
        return termination_limits(mass_min_kg=self.empty_mass_kg, duration_max_s=np.inf)


def simulate_plant_check(check: PlantCheck, *, vehicle=None, table_dir=None, log_every=10, progress=None):
    """Run ``check`` through the plant Diagram (engine off, surfaces neutral: thesis Table 8.4); returns the
    :class:`~nasp_drake.simulation.rk4.SimulationResult` with ``maxima`` (dict) added."""
    from ..model.flight_state import InitialConditions
    from ..model.vehicle import model as M
    from .builders import build_open_loop_diagram
    from .rk4 import FixedStepRK4Simulator

    vehicle = vehicle if vehicle is not None else load_tables(table_dir)
    params = vehicle.params(InitialConditions(launch_time=check.launch_time_s).earth_rotation_angle())
    actuators = np.zeros(M.U_SIZE)
    diagram = build_open_loop_diagram(vehicle, params, actuators)
    context = diagram.create_context(check.initial_vector(), actuators)
    monitor, maxima = diagram.new_maxima_monitor()
    sim = FixedStepRK4Simulator(diagram.diagram, context, dt=check.dt_s, limits=check.limits(), probe=diagram.probe,
                                logger=diagram.log_row, log_every=log_every, monitor=monitor)
    result = sim.run(check.duration_s, progress=progress)
    result.maxima = {"dynamic_pressure_pa": float(maxima[0]), "heat_flux_wm2": float(maxima[1]),
                     "axial_acceleration_g0": float(maxima[2])}
    return result


def scenario_record(scenario) -> dict:
    """A JSON-ready record of an AscentScenario or PlantCheck (angles also in degrees, named ``_deg``)."""
    out = {}
    for f in dataclasses.fields(scenario):
        value = getattr(scenario, f.name)
        if hasattr(value, "_asdict"):
            value = dict(value._asdict())
        elif dataclasses.is_dataclass(value):
            value = dataclasses.asdict(value)
        elif isinstance(value, tuple):
            value = list(value)
        out[f.name] = value
    if "target" in out:
        out["target"]["inclination_deg"] = math.degrees(out["target"]["inclination"])
        out["target"]["raan_deg"] = math.degrees(out["target"]["raan"])
    return out
