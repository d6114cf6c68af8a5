"""DeltaVBudget: the delta-V budget of thesis section 8.4 integrated with the flight, as a Drake LeafSystem."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from .. import budget as B
from ..vehicle import model as M
from .compiled import entry_point


class DeltaVBudget(LeafSystem):
    """Integrals of the budget rates (nasp_drake.budget.budget_rates) as continuous state.

    Our RK4 simulator integrates them with the plant's 14 states in the same steps, as the fast
    path does, so both paths give the same budget.

    Input ports:
        ``state`` (14): the plant state (model.X_* layout).
        ``environment`` (8): model.E_* layout (J2 gravity in I).
        ``loads`` (34): the plant's loads (model.L_* layout) at the same state and held actuators.
    Output port:
        ``delta_v_budget`` (10): the integrals [m/s] in budget.BUDGET_NAMES order.
    """

    def __init__(self, omega_earth: float):
        super().__init__()
        self._omega = float(omega_earth)
        self.DeclareContinuousState(B.B_SIZE)
        self._state_port = self.DeclareVectorInputPort("state", M.X_SIZE)
        self._env_port = self.DeclareVectorInputPort("environment", M.E_SIZE)
        self._loads_port = self.DeclareVectorInputPort("loads", M.L_SIZE)
        self._rates = np.empty(B.B_SIZE)
        self._budget_rates = entry_point(B.budget_rates, np.zeros(M.X_SIZE), np.zeros(M.E_SIZE), np.zeros(M.L_SIZE),
                                         self._omega, self._rates)
        self.DeclareVectorOutputPort("delta_v_budget", B.B_SIZE, self._calc_output,
                                     prerequisites_of_calc={self.xc_ticket()})

    def DoCalcTimeDerivatives(self, context, derivatives):
        self._budget_rates(self._state_port.Eval(context), self._env_port.Eval(context),
                           self._loads_port.Eval(context), self._omega, self._rates)
        derivatives.get_mutable_vector().SetFromVector(self._rates)

    def _calc_output(self, context, output: BasicVector):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())
