"""The winged-cone vehicle as data: table bank, mass properties and geometry, packed for the kernels."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..environment.earth import J2_EARTH, MU_EARTH, OMEGA_EARTH, R_EARTH_MEAN, R_J2_REFERENCE
from . import model as M
from .bundle import build_bundle
from .tables import DEFAULT_TABLE_DIR, TableBank, TableError, load_bank, load_mass_properties

#: geometry rows (tables/geometry.csv ``name``) that the kernels need, in SI
GEOMETRY_KEYS = ("reference_area_m2", "span_m", "mean_aerodynamic_chord_m", "nose_radius_m",
                 "centre_of_thrust_aft_of_mrc_m")


def load_geometry(table_dir: Path | str = DEFAULT_TABLE_DIR) -> dict:
    """tables/geometry.csv as {name: value} (SI)."""
    path = Path(table_dir) / "geometry.csv"
    if not path.exists():
        raise TableError(f"missing table file {path}")
    out = {}
    with path.open(newline="") as fh:
        for lineno, row in enumerate(csv.DictReader(fh), start=2):
            try:
                out[row["name"]] = float(row["value"])
            except (KeyError, TypeError, ValueError):
                raise TableError(f"{path}, row {lineno}: expected columns name,value with a numeric value") from None
    missing = [k for k in GEOMETRY_KEYS if k not in out]
    if missing:
        raise TableError(f"{path}: missing geometry rows {missing}")
    return out


@dataclass
class VehicleData:
    """Everything the plant kernels read about the vehicle.

    ``geometry`` holds at least GEOMETRY_KEYS. ``earth`` constants default to nasp_drake.model.environment.earth.
    """

    bank: TableBank
    mass_table: np.ndarray
    geometry: dict

    def __post_init__(self):
        #: the fused tables every compiled kernel reads (vehicle.bundle.VehicleBundle), built once here
        self.bundle = build_bundle(self.bank, self.mass_table)

    def params(self, earth_angle_at_t0: float = 0.0, mu=MU_EARTH, j2=J2_EARTH, r_j2=R_J2_REFERENCE,
               omega_earth=OMEGA_EARTH, r_earth=R_EARTH_MEAN, density_scale=1.0) -> np.ndarray:
        """Parameter vector (model.P_* layout); ``earth_angle_at_t0`` is the Earth rotation angle at t = 0 [rad],
        ``density_scale`` multiplies the US76 density and pressure (model.environment_kernel)."""
        p = np.zeros(M.P_SIZE)
        g = self.geometry
        p[M.P_S_REF] = g["reference_area_m2"]
        p[M.P_B_REF] = g["span_m"]
        p[M.P_C_REF] = g["mean_aerodynamic_chord_m"]
        p[M.P_COT_AFT_OF_MRC] = g["centre_of_thrust_aft_of_mrc_m"]
        p[M.P_NOSE_RADIUS] = g["nose_radius_m"]
        p[M.P_MU] = mu
        p[M.P_J2] = j2
        p[M.P_R_J2] = r_j2
        p[M.P_OMEGA_EARTH] = omega_earth
        p[M.P_R_EARTH] = r_earth
        p[M.P_EARTH_ANGLE_AT_T0] = earth_angle_at_t0
        p[M.P_DENSITY_SCALE] = density_scale
        return p


def load_vehicle(table_dir: Path | str = DEFAULT_TABLE_DIR) -> VehicleData:
    """The winged-cone vehicle from the digitized TM-102610 tables in ``table_dir``."""
    return VehicleData(load_bank(table_dir), load_mass_properties(table_dir), load_geometry(table_dir))


_PROCESS_CACHE: dict = {}


def cached_vehicle(table_dir: Path | str = DEFAULT_TABLE_DIR) -> VehicleData:
    """:func:`load_vehicle`, loaded once per process and table directory (the optimiser's copies share it).

    The key includes the files' modification times, so an edited table directory is read again.
    """
    root = Path(table_dir).resolve()
    stamp = tuple(sorted((p.name, p.stat().st_mtime_ns) for p in root.glob("*.csv"))) if root.is_dir() else ()
    key = (str(root), stamp)
    vehicle = _PROCESS_CACHE.get(key)
    if vehicle is None:
        vehicle = load_vehicle(root)
        _PROCESS_CACHE.clear()
        _PROCESS_CACHE[key] = vehicle
    return vehicle
