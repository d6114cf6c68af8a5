"""EnvironmentSystem: US76 atmosphere and J2 gravity at the vehicle, as a Drake LeafSystem."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.vehicle import model as M
from .compiled import entry_point


class EnvironmentSystem(LeafSystem):
    """Samples the environment kernel at the plant state.

    Input ports:
        ``state`` (14): the plant state (model.X_* layout).
    Output ports:
        ``environment`` (8): altitude [m], temperature [K], pressure [Pa], density [kg/m^3],
        speed of sound [m/s], gravitational acceleration in I [m/s^2] (model.E_* layout).
    """

    def __init__(self, params: np.ndarray):
        super().__init__()
        self._params = np.asarray(params, dtype=float).copy()
        self._state_port = self.DeclareVectorInputPort("state", M.X_SIZE)
        self._out = np.empty(M.E_SIZE)
        self._environment_kernel = entry_point(M.environment_kernel, np.zeros(M.X_SIZE), self._params, self._out)
        self.DeclareVectorOutputPort("environment", M.E_SIZE, self._calc_environment,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})

    def _calc_environment(self, context, output: BasicVector):
        self._environment_kernel(self._state_port.Eval(context), self._params, self._out)
        output.SetFromVector(self._out)
