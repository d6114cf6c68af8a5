"""The fused vehicle bundle against the per-table lookups it replaces: same bits, one search per axis."""

import numpy as np
import pytest

from nasp_drake.model.vehicle import bundle as V
from nasp_drake.model.vehicle.tables import (CLAMP, LINEAR_ABOVE, LINEAR_LIMITED, TableBank, TableError, locate,
                                             locate_hinted)
from synthetic import synthetic_tables

DEG = np.pi / 180
MASS = np.array([[59968.0, 4.0, 1.0e6, 8.0e6, 8.3e6], [136079.0, 3.0, 1.6e6, 1.2e7, 1.25e7]])


@pytest.fixture(scope="module")
def bank():
    return TableBank.from_tables(synthetic_tables())


def test_fused_lookups_equal_the_per_table_lookups_bit_for_bit(bank):
    veh = V.build_bundle(bank, MASS)
    point = V.new_aero_point()
    rng = np.random.default_rng(3)
    for _ in range(300):
        # inside and outside the grids (extrapolation rules of Table 4.4 included)
        mach = rng.uniform(0.0, 30.0)
        alpha = rng.uniform(-4.0, 15.0) * DEG
        deltas = rng.uniform(-25.0, 25.0, 3) * DEG
        canard = rng.uniform(-25.0, 25.0) * DEG
        V.point_locate(veh, point, mach, alpha, *deltas)
        for k, name in enumerate(V.BASIC_SLOTS):
            assert V.basic_value(veh, point, k) == bank.lookup(name, mach, alpha)
        for s, surface in enumerate(V.SURFACE_NAMES):
            for k, pattern in enumerate(V.SURFACE_SLOTS):
                name = pattern.format(surface)
                if name in bank.ids:
                    assert V.surface_value(veh, point, s, k) == bank.lookup(name, mach, deltas[s], alpha), name
                    other = deltas[(s + 1) % 3]
                    assert V.surface_value_at(veh, point, s, k, other) == bank.lookup(name, mach, other, alpha)
        V.point_locate_canard(veh, point, mach, canard, alpha)
        for k, name in enumerate(V.CANARD_SLOTS):
            assert V.canard_value(veh, point, k) == bank.lookup(name, mach, canard, alpha)
        q, phi = rng.uniform(-1e4, 3e5), rng.uniform(-1.0, 12.0)
        for k, name in enumerate(V.ENGINE_SLOTS):
            assert V.engine_value(veh, point, k, mach, q, phi) == bank.lookup(name, mach, q, phi)
        assert V.isp_value(veh, point, mach, q, phi) == bank.lookup("Isp", mach, q, phi)


@pytest.mark.parametrize("mode", [CLAMP, LINEAR_LIMITED, LINEAR_ABOVE])
def test_the_hinted_search_returns_the_search_result_for_any_hint(mode):
    grid = np.array([0.0, 0.5, 1.0, 2.5, 4.0, 7.0])
    for x in np.concatenate([grid, np.linspace(-1.0, 8.0, 97), [np.nan]]):
        expected = locate(grid, x, mode, -0.5, 7.5)
        for hint in range(-2, grid.size + 1):
            got = locate_hinted(grid, x, mode, -0.5, 7.5, hint)
            assert got[0] == expected[0] and (got[1] == expected[1] or (np.isnan(got[1]) and np.isnan(expected[1])))


def test_tables_on_different_grids_are_refused_by_name(bank):
    tables = synthetic_tables()
    t = tables["Cm_basic"]
    tables["Cm_basic"] = type(t)(t.name, t.axis_names, [t.grids[0][:-1], t.grids[1]], t.values[:-1])
    with pytest.raises(TableError, match="Cm_basic"):
        V.build_bundle(TableBank.from_tables(tables), MASS)


def test_the_vehicle_is_loaded_once_per_process_and_again_after_an_edit(tmp_path):
    import os
    import pickle

    from nasp_drake.campaign.problem import AscentProblem
    from nasp_drake.model.vehicle.data import cached_vehicle
    from synthetic import write_synthetic_table_dir

    write_synthetic_table_dir(tmp_path)
    first = cached_vehicle(tmp_path)
    assert cached_vehicle(tmp_path) is first
    problem = AscentProblem(table_dir=tmp_path)
    copy = pickle.loads(pickle.dumps(problem))  # what pygmo does at every evolve
    assert copy.vehicle is first
    path = tmp_path / "CD_basic.csv"
    os.utime(path, ns=(path.stat().st_atime_ns, path.stat().st_mtime_ns + 10**9))
    assert cached_vehicle(tmp_path) is not first
