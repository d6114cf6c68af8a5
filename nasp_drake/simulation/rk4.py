"""Our fixed-step classical RK4 simulator over a Drake Diagram (Drake ships no classical RK4).

At each step start the periodic discrete updates of the diagram (the zero-order hold and the
memory of the G&C systems, all at one period) are applied, as Drake's own Simulator would at
that instant; the continuous state is then advanced by one classical RK4 step with the
diagram's time derivatives, the discrete state (and so the held actuator commands) frozen over
the four stages (thesis section 7.2.3). After each step the termination kernel is evaluated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .integrator import rk4_combine, rk4_stage_state
from ..outcome.termination import REASONS, RUNNING, T_SIZE, termination_code






@dataclass
class SimulationResult:
    """What a run produced. ``log`` has one row per logged step (see ``logger``)."""

    reason: str
    time_s: float
    state: np.ndarray
    steps: int
    log: pd.DataFrame = field(default_factory=pd.DataFrame)


class FixedStepRK4Simulator:
    """Classical RK4 at a fixed step over ``diagram``.

    ``probe(context) -> (altitude_m, alpha_rad)`` gives the quantities the termination kernel
    needs; ``logger(context) -> dict`` gives one log row; ``monitor(context)`` is called after
    every step (e.g. to track maxima); ``update_period`` is the period of the diagram's discrete
    updates (applied at the step starts that fall on a multiple of it).
    """

    def __init__(self, diagram, context, dt=0.1, update_period=0.1, limits=None, probe=None, logger=None,
                 log_every=1, monitor=None):
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        ratio = update_period / dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"the update period {update_period} s must be a whole multiple of dt = {dt} s")
        if int(log_every) < 1:
            raise ValueError(f"log_every must be a positive integer, got {log_every!r}")
        self.diagram = diagram
        self.context = context
        self.dt = float(dt)
        self.steps_per_update = int(round(ratio))
        self.limits = None if limits is None else np.ascontiguousarray(limits, dtype=float)
        self.probe = probe
        self.logger = logger
        self.log_every = int(log_every)
        self.monitor = monitor
        self._derivatives = diagram.AllocateTimeDerivatives()
        self._has_discrete = context.num_discrete_state_groups() > 0
        # the compiled termination check, called without numba's per-call type dispatch
        from ..systems.compiled import entry_point
        n = context.get_continuous_state_vector().size()
        self._termination_code = entry_point(termination_code, 0.0, np.zeros(n), 0.0, 0.0, np.zeros(T_SIZE))
        # the RK4 arithmetic in two compiled calls per stage-combination instead of a dozen numpy temporaries
        v = np.zeros(n)
        self._stage_state = entry_point(rk4_stage_state, v, v, 0.0, v)
        self._combine = entry_point(rk4_combine, v, v, v, v, v, 0.0, v)
        self._xs = np.empty(n)

    def _f(self, t, x):
        # one call sets both (one invalidation pass over the Diagram's caches)
        self.context.SetTimeAndContinuousState(t, x)
        self.diagram.CalcTimeDerivatives(self.context, self._derivatives)
        return self._derivatives.CopyToVector()

    def apply_discrete_updates(self):
        if self._has_discrete:
            updated = self.diagram.EvalUniquePeriodicDiscreteUpdate(self.context)
            self.context.SetDiscreteState(updated)

    def step(self, step_index, t_start=None):
        """Advance one step; times are t_start + k dt (no accumulated round-off, as the fast path)."""
        ctx, dt = self.context, self.dt
        t = ctx.get_time() if t_start is None else t_start + step_index * dt
        if step_index % self.steps_per_update == 0:
            self.apply_discrete_updates()
        x, xs, half = ctx.get_continuous_state_vector().CopyToVector(), self._xs, 0.5 * dt
        k1 = self._f(t, x)
        self._stage_state(x, k1, half, xs)
        k2 = self._f(t + half, xs)
        self._stage_state(x, k2, half, xs)
        k3 = self._f(t + half, xs)
        self._stage_state(x, k3, dt, xs)
        k4 = self._f(t + dt, xs)
        x_new = np.empty_like(x)
        self._combine(x, k1, k2, k3, k4, dt, x_new)
        ctx.SetTimeAndContinuousState(t + dt if t_start is None else t_start + (step_index + 1) * dt, x_new)
        return x_new

    def run(self, duration_s, progress=None) -> SimulationResult:
        """Advance until a termination condition or ``duration_s``; the reason is recorded."""
        if not (duration_s >= 0.0 and math.isfinite(duration_s)):
            raise ValueError(f"duration_s must be a non-negative number, got {duration_s!r}")
        n_steps = int(round(duration_s / self.dt))
        t_start = self.context.get_time()
        rows = []
        if self.logger is not None:
            rows.append(self.logger(self.context))
        code = RUNNING
        steps = 0
        for i in range(n_steps):
            x = self.step(i, t_start)
            steps += 1
            if self.limits is not None:
                altitude, alpha = self.probe(self.context) if self.probe is not None else (0.0, 0.0)
                code = self._termination_code(self.context.get_time() - t_start, x, float(altitude), float(alpha),
                                              self.limits)
            elif not np.all(np.isfinite(x)):
                code = 7
            if self.monitor is not None:
                self.monitor(self.context)
            if self.logger is not None and (code != RUNNING or steps % self.log_every == 0):
                rows.append(self.logger(self.context))
            if progress is not None:
                progress(steps, n_steps)
            if code != RUNNING:
                break
        reason = REASONS[code] if code != RUNNING else "duration_reached"
        return SimulationResult(reason, self.context.get_time(),
                                self.context.get_continuous_state_vector().CopyToVector(), steps,
                                pd.DataFrame(rows))
