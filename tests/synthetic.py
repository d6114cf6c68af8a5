"""Synthetic vehicle data for physics tests that must not depend on the digitized TM tables.

The shapes are smooth and of the winged-cone's order of magnitude; none of it is TM data.
"""

import numpy as np

from nasp_drake.model.vehicle.data import VehicleData
from nasp_drake.model.vehicle.tables import TABLE_AXES, GridTable, TableBank

DEG = np.pi / 180
MACH = np.array([0.3, 0.9, 2.0, 10.0, 24.2])
ALPHA = np.array([-1, 0, 2, 6, 12]) * DEG
DELTA = np.array([-20, -10, 0, 10, 20]) * DEG
ENGINE_MACH = np.array([0.0, 2.0, 6.0, 15.0, 25.0])
ENGINE_Q = np.array([0.0, 7000.0, 50000.0, 240000.0])
ENGINE_PHI = np.array([0.0, 0.5, 1.0, 2.0, 10.0])


def synthetic_tables():
    m, a = np.meshgrid(MACH, ALPHA, indexing="ij")
    basic = {
        "CD_basic": 0.02 + 0.5 * a**2, "CL_basic": 0.05 + 2.0 * a, "Cm_basic": 0.01 - 0.3 * a,
        "CY_beta": -0.5 + 0 * a, "Cl_beta": -0.05 + 0 * a, "Cn_beta": 0.1 + 0 * a,
        "Cl_p": -0.2 + 0 * a, "Cl_r": 0.05 + 0 * a, "Cm_q": -1.0 + 0 * a, "Cn_p": -0.02 + 0 * a, "Cn_r": -0.3 + 0 * a,
    }
    tables = {k: GridTable(k, ("mach", "alpha"), [MACH, ALPHA], v) for k, v in basic.items()}
    mm, dd, aa = np.meshgrid(MACH, DELTA, ALPHA, indexing="ij")
    even = 0.2 * dd**2 * (1 + aa)
    odd = 0.3 * dd * (1 + aa) / (1 + 0.1 * mm)
    for c, v in {"CD": even, "CL": -odd, "Cm": 0.5 * odd, "CY": 0.1 * odd, "Cl": 0.2 * odd, "Cn": 0.05 * odd}.items():
        tables[f"{c}_elevon_right"] = GridTable(f"{c}_elevon_right", ("mach", "delta", "alpha"), [MACH, DELTA, ALPHA], v)
        sign = -1.0 if c in ("CY", "Cl", "Cn") else 1.0
        tables[f"{c}_elevon_left"] = GridTable(f"{c}_elevon_left", ("mach", "delta", "alpha"), [MACH, DELTA, ALPHA], sign * v)
    for c, v in {"CD": even, "CY": 0.4 * odd, "Cl": 0.03 * odd, "Cm": 0 * odd, "Cn": -0.2 * odd}.items():
        tables[f"{c}_rudder"] = GridTable(f"{c}_rudder", ("mach", "delta", "alpha"), [MACH, DELTA, ALPHA], v)
    for c, v in {"CD": even, "CL": 0.5 * odd, "Cm": 0.8 * odd}.items():
        tables[f"{c}_canard"] = GridTable(f"{c}_canard", ("mach", "delta", "alpha"), [MACH, DELTA, ALPHA], v)
    em, eq, ep = np.meshgrid(ENGINE_MACH, ENGINE_Q, ENGINE_PHI, indexing="ij")
    tables["CT"] = GridTable("CT", ("mach", "dynamic_pressure", "equivalence_ratio"), [ENGINE_MACH, ENGINE_Q, ENGINE_PHI],
                             200.0 * ep / (1 + 0.05 * em))
    tables["Isp"] = GridTable("Isp", ("mach", "dynamic_pressure", "equivalence_ratio"), [ENGINE_MACH, ENGINE_Q, ENGINE_PHI],
                              3000.0 + 0 * ep)
    assert set(tables) <= set(TABLE_AXES)  # (a missing table is refused when the bundle is built)
    return tables


def synthetic_vehicle() -> VehicleData:
    mass_table = np.array([[59968.0, 4.0, 1.0e6, 8.0e6, 8.3e6], [136079.0, 3.0, 1.6e6, 1.2e7, 1.25e7]])
    geometry = {"reference_area_m2": 334.73, "span_m": 18.288, "mean_aerodynamic_chord_m": 24.384,
                "nose_radius_m": 0.1, "centre_of_thrust_aft_of_mrc_m": 19.1}
    return VehicleData(TableBank.from_tables(synthetic_tables()), mass_table, geometry)


def write_synthetic_table_dir(path):
    """The synthetic vehicle as CSV files, for tests of the loaders and the command line."""
    from nasp_drake.model.vehicle.tables import MASS_COLUMNS, save_grid_table

    vehicle = synthetic_vehicle()
    for table in synthetic_tables().values():
        save_grid_table(table, path)
    np.savetxt(path / "mass_properties.csv", vehicle.mass_table, delimiter=",", header=",".join(MASS_COLUMNS),
               comments="", fmt="%.12g")
    with open(path / "geometry.csv", "w") as fh:
        fh.write("name,value,unit,source\n")
        for k, v in vehicle.geometry.items():
            fh.write(f"{k},{v},,synthetic test data\n")
    return path
