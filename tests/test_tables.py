"""Table loader and interpolation kernels (thesis eqs 7.2-7.7, Table 4.4)."""

import csv
from pathlib import Path

import numpy as np
import pytest

from nasp_drake.model.vehicle import tables as T

DEG = np.pi / 180
MACHS = [0.3, 0.7, 0.9, 1.5, 2.5, 4.0, 6.0, 10.0, 15.0, 20.0, 24.2]
ALPHAS = [-1, 0, 1, 2, 4, 6, 8, 10, 12]
DELTAS = [-20, -10, 0, 10, 20]
REPO_TABLES = Path(__file__).resolve().parents[1] / "tables"


def write_table(path, columns, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        w.writerows(rows)


def trilinear_function(m, d, a):
    # multilinear in (mach, delta_deg, alpha_deg): reproduced exactly by trilinear interpolation
    return 0.01 + 0.002 * m - 0.0007 * d + 0.003 * a + 1e-4 * m * d - 2e-4 * d * a + 5e-5 * m * a + 1e-6 * m * d * a


@pytest.fixture
def increment_dir(tmp_path):
    rows = [[m, d, a, trilinear_function(m, d, a), "3", "a", 23, "snapped"] for m in MACHS for d in DELTAS for a in ALPHAS]
    write_table(tmp_path / "Cl_elevon_right.csv",
                ["mach", "delta_deg", "alpha_deg", "value", "figure", "panel", "page", "method"], rows)
    rows = [[m, a, 0.02 + 0.001 * a * a + 0.0005 * m] for m in MACHS for a in ALPHAS]
    write_table(tmp_path / "CD_basic.csv", ["mach", "alpha_deg", "value"], rows)
    return tmp_path


def test_exact_at_nodes_and_multilinear_between(increment_dir):
    bank = T.load_bank(increment_dir, names=["Cl_elevon_right", "CD_basic"])
    for m in MACHS:
        for d in DELTAS:
            for a in ALPHAS:
                assert bank.lookup("Cl_elevon_right", m, d * DEG, a * DEG) == pytest.approx(trilinear_function(m, d, a), abs=1e-13)
    rng = np.random.default_rng(3)
    for _ in range(200):
        m, d, a = rng.uniform(0.3, 24.2), rng.uniform(-20, 20), rng.uniform(-1, 12)
        assert bank.lookup("Cl_elevon_right", m, d * DEG, a * DEG) == pytest.approx(trilinear_function(m, d, a), abs=1e-12)


def test_linear_between_nodes_of_a_curved_table(increment_dir):
    bank = T.load_bank(increment_dir, names=["CD_basic"])
    # between alpha nodes 4 and 6 the quadratic table is interpolated along the chord
    v4, v6 = (0.02 + 0.001 * a * a + 0.0005 * 2.5 for a in (4, 6))
    assert bank.lookup("CD_basic", 2.5, 5.0 * DEG) == pytest.approx(0.5 * (v4 + v6), abs=1e-14)


def test_extrapolation_rules_of_table_4_4(increment_dir):
    bank = T.load_bank(increment_dir, names=["Cl_elevon_right"])
    f = lambda m, d, a: bank.lookup("Cl_elevon_right", m, d * DEG, a * DEG)
    # angle of attack: linear to -2 and 13 deg, constant beyond
    assert f(4.0, 10, -2) == pytest.approx(trilinear_function(4.0, 10, -2), abs=1e-12)
    assert f(4.0, 10, 13) == pytest.approx(trilinear_function(4.0, 10, 13), abs=1e-12)
    assert f(4.0, 10, -5) == pytest.approx(f(4.0, 10, -2), abs=1e-15)
    assert f(4.0, 10, 20) == pytest.approx(f(4.0, 10, 13), abs=1e-15)
    # Mach: linear above 24.2 (unlimited), constant below 0.3
    assert f(30.0, 10, 3) == pytest.approx(trilinear_function(30.0, 10, 3), abs=1e-12)
    assert f(0.0, 10, 3) == pytest.approx(f(0.3, 10, 3), abs=1e-15)
    # deflection: clamped
    assert f(4.0, 25, 3) == pytest.approx(f(4.0, 20, 3), abs=1e-15)
    assert f(4.0, -30, 3) == pytest.approx(f(4.0, -20, 3), abs=1e-15)


def test_symmetric_lookup_of_an_odd_table(tmp_path):
    rows = [[m, d, a, np.sin(d * DEG) * (1 + 0.1 * a) / m] for m in MACHS for d in DELTAS for a in ALPHAS]
    write_table(tmp_path / "Cl_rudder.csv", ["mach", "delta_deg", "alpha_deg", "value"], rows)
    bank = T.load_bank(tmp_path, names=["Cl_rudder"])
    rng = np.random.default_rng(5)
    for _ in range(100):
        m, d, a = rng.uniform(0.3, 24.2), rng.uniform(-20, 20), rng.uniform(-1, 12)
        assert bank.lookup("Cl_rudder", m, d * DEG, a * DEG) == pytest.approx(-bank.lookup("Cl_rudder", m, -d * DEG, a * DEG), abs=1e-15)


def test_derivative_tables(tmp_path):
    # linear in phi -> derivative exact everywhere; forward/central/backward rules at nodes
    qs = [0.0, 7182.0, 47880.0]
    phis = [0.0, 0.5, 1.0, 2.0, 4.0]
    rows = [[m, q, p, 100 + 3000 * p + 0.01 * q + 5 * m] for m in [0.0, 2.0, 6.0] for q in qs for p in phis]
    write_table(tmp_path / "CT.csv", ["mach", "dynamic_pressure_pa", "equivalence_ratio", "value"], rows)
    rows = [[m, a, 0.01 * a * a] for m in MACHS for a in ALPHAS]
    write_table(tmp_path / "CL_basic.csv", ["mach", "alpha_deg", "value"], rows)
    bank = T.load_bank(tmp_path, names=["CT", "CL_basic"])
    for p in [0.0, 0.3, 1.7, 4.0]:
        assert bank.lookup("dCT/dequivalence_ratio", 3.0, 20000.0, p) == pytest.approx(3000.0, rel=1e-12)
    # CL = 0.01 alpha_deg^2 ; at inner node alpha = 4 deg the central difference over (2, 6) is 0.08 per deg
    d = bank.lookup("dCL_basic/dalpha", 1.5, 4.0 * DEG)
    assert d == pytest.approx((0.01 * 36 - 0.01 * 4) / (4 * DEG), rel=1e-12)
    # first node forward difference, last node backward difference (eqs 7.5, 7.6)
    assert bank.lookup("dCL_basic/dalpha", 1.5, -1.0 * DEG) == pytest.approx((0.0 - 0.01) / (1 * DEG), rel=1e-12)
    assert bank.lookup("dCL_basic/dalpha", 1.5, 12.0 * DEG) == pytest.approx((1.44 - 1.0) / (2 * DEG), rel=1e-12)


def test_curves_digitized_at_their_own_abscissae_are_completed_exactly(tmp_path):
    """Each (Mach, q) curve has its own phi markers: resampled on the union grid, it is the same polyline."""
    rows = []
    curves = {0.0: [0.0, 0.67, 1.21, 2.99, 10.0], 2.0: [0.0, 0.71, 1.42, 2.99, 10.0]}
    f = lambda m, q, p: 100.0 * min(p, 3.0) + 10.0 * m + 1e-3 * q
    for m, phis in curves.items():
        for q in (0.0, 47880.0):
            rows += [[m, q, p, f(m, q, p)] for p in phis]
    # a legend entry missing in one panel is interpolated between its neighbours
    rows += [[2.0, 95760.0, p, f(2.0, 95760.0, p)] for p in curves[2.0]]
    rows += [[2.0, 23940.0, p, f(2.0, 23940.0, p)] for p in curves[2.0]]
    rows += [[0.0, 95760.0, p, f(0.0, 95760.0, p)] for p in curves[0.0]]
    write_table(tmp_path / "CT.csv", ["mach", "dynamic_pressure_pa", "equivalence_ratio", "value"], rows)
    table = T.load_grid_table("CT", tmp_path)
    assert np.all(np.isfinite(table.values))
    bank = T.TableBank.from_tables({"CT": table}, derivatives=())
    for m, phis in curves.items():
        for p in np.linspace(0, 10, 41):
            # piecewise linear through the curve's own markers (f is linear between them)
            expected = np.interp(p, phis, [f(m, 0.0, x) for x in phis])
            assert bank.lookup("CT", m, 0.0, p) == pytest.approx(expected, abs=1e-9)
    assert bank.lookup("CT", 0.0, 23940.0, 1.0) == pytest.approx(0.5 * (bank.lookup("CT", 0.0, 0.0, 1.0) + bank.lookup("CT", 0.0, 47880.0, 1.0)))


def test_mass_lookup(tmp_path):
    write_table(tmp_path / "mass_properties.csv", list(T.MASS_COLUMNS),
                [[60000.0, 20.0, 1e6, 8e6, 8e6], [136000.0, 25.0, 2e6, 12e6, 12e6]])
    table = T.load_mass_properties(tmp_path)
    out = T.mass_lookup(table, 98000.0)
    assert out[0] == pytest.approx(22.5) and out[3] == pytest.approx(10e6)
    assert T.mass_lookup(table, 10.0)[0] == pytest.approx(20.0)


def test_errors_name_the_file_and_row(tmp_path):
    with pytest.raises(T.TableError, match="missing table file"):
        T.load_grid_table("CD_basic", tmp_path)
    write_table(tmp_path / "CD_basic.csv", ["mach", "alpha_deg", "value"], [[0.3, 0, 0.01], [0.3, 1, "abc"]])
    with pytest.raises(T.TableError, match=r"CD_basic.csv, row 3: non-numeric"):
        T.load_grid_table("CD_basic", tmp_path)
    write_table(tmp_path / "CD_basic.csv", ["mach", "alpha", "value"], [[0.3, 0, 0.01]])
    with pytest.raises(T.TableError, match="missing column"):
        T.load_grid_table("CD_basic", tmp_path)
    write_table(tmp_path / "CD_rudder.csv", ["mach", "delta_deg", "alpha_deg", "value"],
                [[0.3, 0, 0, 0.01], [0.3, 10, 0, 0.02], [0.7, 0, 0, 0.0], [0.7, 10, 1, 0.02], [0.7, 20, 1, 0.03]])
    with pytest.raises(T.TableError, match="incomplete grid"):
        T.load_grid_table("CD_rudder", tmp_path)  # delta 20 at Mach 0.3 lies outside that panel's legend
    write_table(tmp_path / "CD_basic.csv", ["mach", "alpha_deg", "value"], [[0.3, 0, 0.01], [0.3, 0, 0.02]])
    with pytest.raises(T.TableError, match="duplicate"):
        T.load_grid_table("CD_basic", tmp_path)
    with pytest.raises(T.TableError, match="unknown table"):
        T.load_grid_table("CX_nothing", tmp_path)


def _repo_csvs():
    return sorted(p for p in REPO_TABLES.glob("*.csv"))


@pytest.mark.parametrize("path", _repo_csvs(), ids=lambda p: p.stem)
def test_every_committed_csv_matches_its_schema(path):
    """Every table in tables/ loads onto a complete grid in its declared units and ranges."""
    name = path.stem
    if name == "mass_properties":
        data = T.load_mass_properties(REPO_TABLES)
        assert np.all(data[:, 2:] > 0)
        return
    if name == "geometry":
        with open(path) as fh:
            header = next(csv.reader(fh))
        assert header[:3] == ["name", "value", "unit"]
        return
    assert name in T.TABLE_AXES, f"{path.name} is not a declared table"
    table = T.load_grid_table(name, REPO_TABLES)
    for axis, grid in zip(table.axis_names, table.grids):
        if axis == "alpha":
            assert -1.01 * DEG <= grid.min() and grid.max() <= 12.01 * DEG
        if axis == "mach":  # aerodynamics: Mach 0.3-24.2; engine (Figs 34-35): Mach 0-25
            assert 0.0 <= grid.min() and grid.max() <= (25.0 if name in ("CT", "Isp") else 24.2)
        if axis == "delta":
            assert np.all(np.abs(grid) <= 20.01 * DEG)
