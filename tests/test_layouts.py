"""Every vector is laid out once, slot by slot with unit and meaning (runtime.layout.VectorLayout)."""

import pytest

from nasp_drake.gnc import layout as C
from nasp_drake.model.vehicle import layout as L
from nasp_drake.model.vehicle import model as M
from nasp_drake.runtime.layout import VectorLayout

LAYOUTS = (L.STATE, L.ACTUATOR, L.ENVIRONMENT, L.PARAMETER, L.COEFFICIENT, L.LOADS, C.SETTINGS, C.COMMANDS)


def test_offsets_follow_the_slot_sizes():
    layout = VectorLayout("v", (("a", 3, "m", "first"), ("b", 1, "-", "second"), ("c", 2, "s", "third")))
    assert layout.offsets == (0, 3, 4) and layout.size == 6
    assert layout.names() == ("a_0", "a_1", "a_2", "b", "c_0", "c_1")
    table = layout.table()
    assert "0:3" in table and "4:6" in table and "third" in table


@pytest.mark.parametrize("layout", LAYOUTS, ids=lambda lay: lay.name)
def test_every_slot_has_a_unique_name_a_unit_and_a_meaning(layout):
    names = [s.name for s in layout.slots]
    assert len(names) == len(set(names))
    assert all(s.size >= 1 and s.unit and s.meaning for s in layout.slots)


def test_the_kernel_constants_are_the_layouts_offsets():
    assert (M.X_POSITION, M.X_VELOCITY, M.X_QUAT, M.X_RATE, M.X_MASS, M.X_SIZE) == (0, 3, 6, 10, 13, 14)
    assert M.U_SIZE == 9 and M.E_SIZE == 8 and M.E_GRAVITY == 5 and M.P_SIZE == 12 and M.P_DENSITY_SCALE == 11
    assert M.L_COEFF + L.COEFF_SIZE == M.L_SIZE == len(M.LOAD_NAMES) == 34
    assert M.LOAD_NAMES[M.L_COEFF + L.COEFF_LIFT] == "CL" and M.LOAD_NAMES[M.L_M_RCS] == "rcs_moment_x_nm"
    assert C.G_SIZE == C.G_ALPHA_D + C.N_ALPHA_NODES and C.C_SIZE == 14
    assert C.SETTINGS.slots[C.G_PHI_MAX].name == "max_equivalence_ratio"
    assert C.COMMANDS.slots[C.C_BANK_CMD].unit == "rad"
