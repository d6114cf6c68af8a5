"""Vehicle data tables of NASA TM-102610 on regular grids, and their numba interpolation kernels.

The CSVs in ``tables/`` (digitized from the TM, see ``tables/README.md``) are long-format: one
row per point with grid columns (``mach``, ``alpha_deg``, ``delta_deg``,
``dynamic_pressure_pa``, ``equivalence_ratio``) and ``value``. They are loaded once into a
:class:`TableBank`: every table (and every derivative table) lives in three flat arrays, and
:meth:`TableBank.lookup` (the compiled :func:`bank_lookup`) gives any table by name. The simulations
read the same tables fused by :mod:`nasp_drake.model.vehicle.bundle`, which locates each coordinate once
per evaluation with the same :func:`locate` and the same arithmetic (tests/test_bundle.py holds the two
equal). Angles are converted to radians at load time; nothing in degrees passes this module.

Interpolation is linear, bilinear and trilinear (thesis eqs 7.2-7.4). Outside the tabulated
range each axis follows thesis Table 4.4:

=====================  ==========================  ===========================================
axis                   tabulated                   outside
=====================  ==========================  ===========================================
angle of attack        [-1, 12] deg                linear to [-2, 13] deg, constant beyond
Mach number            [0.3 (0 engine), 24.2]      linear above 24.2; constant below (assumed:
                                                   the TM gives no aerodynamics below 0.3)
deflections            legend values               clamped (G&C limits them to the range)
dynamic pressure       TM legend                   clamped
equivalence ratio      TM grid                     clamped
vehicle mass           [59968, 136079] kg          clamped
=====================  ==========================  ===========================================

Derivative tables (``d<name>/d<axis>``) are computed at the nodes with forward, central and
backward differences (eqs 7.5-7.7) and interpolated like the values.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit
from numba.extending import register_jitable

#: the one setting that points nasp_drake at another folder of vehicle tables
TABLES_ENV = "NASP_DRAKE_TABLES"
#: the tables shipped inside an installed package (pyproject maps the repository's tables/ here)
PACKAGED_TABLE_DIR = Path(__file__).resolve().parents[2] / "vehicle_data"
#: the repository's tables/ folder (a source checkout or an editable install)
SOURCE_TABLE_DIR = Path(__file__).resolve().parents[3] / "tables"


def default_table_dir() -> Path:
    """Where the CSVs live: ``$NASP_DRAKE_TABLES`` if set, else the repository's ``tables/`` (source
    checkout, editable install), else the copy shipped in the package (``pip install .``)."""
    if os.environ.get(TABLES_ENV):
        return Path(os.environ[TABLES_ENV])
    if (SOURCE_TABLE_DIR / "CD_basic.csv").is_file() or not PACKAGED_TABLE_DIR.is_dir():
        return SOURCE_TABLE_DIR
    return PACKAGED_TABLE_DIR


DEFAULT_TABLE_DIR = default_table_dir()


def require_table_dir(table_dir) -> Path:
    """``table_dir`` as a Path; a TableError naming it and the setting if it is not a folder."""
    path = Path(table_dir)
    if not path.is_dir():
        raise TableError(f"vehicle table folder {path} does not exist (give --tables DIR or set {TABLES_ENV})")
    return path

# extrapolation modes of an axis
CLAMP = 0  #: constant beyond the end nodes
LINEAR_LIMITED = 1  #: linear extrapolation up to [lower_limit, upper_limit], constant beyond
LINEAR_ABOVE = 2  #: constant below the first node, linear (unlimited) above the last

DEG = np.pi / 180.0

#: grid axis -> (CSV column, factor to SI, extrapolation mode, lower limit, upper limit) in SI
AXIS_RULES = {
    "alpha": ("alpha_deg", DEG, LINEAR_LIMITED, -2.0 * DEG, 13.0 * DEG),
    "mach": ("mach", 1.0, LINEAR_ABOVE, 0.0, 0.0),
    "delta": ("delta_deg", DEG, CLAMP, 0.0, 0.0),
    "dynamic_pressure": ("dynamic_pressure_pa", 1.0, CLAMP, 0.0, 0.0),
    "equivalence_ratio": ("equivalence_ratio", 1.0, CLAMP, 0.0, 0.0),
}

_BASIC = ("mach", "alpha")
_INCREMENT = ("mach", "delta", "alpha")
_ENGINE = ("mach", "dynamic_pressure", "equivalence_ratio")

#: every gridded table, its axes (outer to inner) and the TM figure it comes from
TABLE_AXES = {
    "CD_basic": _BASIC, "CL_basic": _BASIC, "Cm_basic": _BASIC,
    "CY_beta": _BASIC, "Cl_beta": _BASIC, "Cn_beta": _BASIC,
    "Cl_p": _BASIC, "Cl_r": _BASIC, "Cm_q": _BASIC, "Cn_p": _BASIC, "Cn_r": _BASIC,
    **{f"{c}_{s}": _INCREMENT for s in ("elevon_right", "elevon_left") for c in ("CD", "CL", "CY", "Cl", "Cm", "Cn")},
    **{f"{c}_rudder": _INCREMENT for c in ("CD", "CY", "Cl", "Cm", "Cn")},
    **{f"{c}_canard": _INCREMENT for c in ("CD", "CL", "Cm")},
    "CT": _ENGINE, "Isp": _ENGINE,
}

#: derivative tables the guidance and control need: (table, axis)
DERIVATIVES = (
    [(f"{c}_basic", "alpha") for c in ("CD", "CL", "Cm")]
    + [(f"{c}_{s}", "delta") for s in ("elevon_right", "elevon_left", "rudder") for c in ("CY", "Cl", "Cm", "Cn", "CD")]
    + [(f"{c}_{s}", "delta") for s in ("elevon_right", "elevon_left") for c in ("CL",)]
    + [(f"{c}_canard", "delta") for c in ("CD", "CL", "Cm")]
    + [(f"{c}_{s}", "alpha") for s in ("elevon_right", "elevon_left", "canard") for c in ("CD", "CL", "Cm")]
    + [("CT", "equivalence_ratio")]
)

MASS_COLUMNS = ("mass_kg", "x_cg_m", "Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2")


class TableError(ValueError):
    """A table file is missing or malformed; the message names the file and the row."""


def derivative_name(table: str, axis: str) -> str:
    return f"d{table}/d{axis}"


# ----------------------------------------------------------------------------- kernels

@register_jitable
def locate_hinted(grid, x, mode, lower_limit, upper_limit, hint):
    """The interval of ``x`` in ``grid`` (see :func:`locate`), trying the interval ``hint`` before the binary
    search (same result, fewer branches).

    Inside the grid the search finds the one interval with grid[i] <= x < grid[i + 1]; when ``hint``
    is that interval it is returned directly. ``hint`` < 0 or out of range: plain search.
    """
    n = grid.shape[0]
    if n == 1:
        return 0, 0.0
    if mode == LINEAR_LIMITED:
        if x < lower_limit:
            x = lower_limit
        elif x > upper_limit:
            x = upper_limit
    first = grid[0]
    last = grid[n - 1]
    if x <= first:
        if mode == LINEAR_LIMITED:
            return 0, (x - first) / (grid[1] - first)
        return 0, 0.0
    if x >= last:
        if mode == LINEAR_LIMITED or mode == LINEAR_ABOVE:
            return n - 2, (x - grid[n - 2]) / (last - grid[n - 2])
        return n - 2, 1.0
    if 0 <= hint <= n - 2 and grid[hint] <= x < grid[hint + 1]:
        lo = hint
    else:
        lo = 0
        hi = n - 1
        while hi - lo > 1:
            mid = (lo + hi) >> 1
            if grid[mid] <= x:
                lo = mid
            else:
                hi = mid
    g0 = grid[lo]
    return lo, (x - g0) / (grid[lo + 1] - g0)


@register_jitable
def locate(grid, x, mode, lower_limit, upper_limit):
    """Interval index i and weight t with value = (1 - t) v[i] + t v[i+1] (t outside [0, 1] extrapolates), by
    the per-axis rules of thesis Table 4.4 (``mode``): :func:`locate_hinted` without a hint."""
    return locate_hinted(grid, x, mode, lower_limit, upper_limit, np.intp(-1))


# meta layout per table: [ndim, value_offset, (axis_offset, axis_length, mode) * 3]
META_WIDTH = 11


@njit(cache=True)
def bank_lookup(meta, axes, limits, values, table, x0, x1, x2):
    """Value of table ``table`` of a bank at (x0, x1, x2) (unused trailing coordinates ignored).

    Linear / bilinear / trilinear interpolation as thesis eqs 7.2-7.4 (the innermost axis is
    interpolated first), with the per-axis extrapolation rules of thesis Table 4.4. Written
    without temporary arrays: it is the innermost call of every simulation.
    """
    ndim = meta[table, 0]
    voff = meta[table, 1]
    a0, n0 = meta[table, 2], meta[table, 3]
    i0, t0 = locate(axes[a0:a0 + n0], x0, meta[table, 4], limits[table, 0], limits[table, 1])
    if ndim == 1:
        return (1.0 - t0) * values[voff + i0] + t0 * values[voff + i0 + 1] if n0 > 1 else values[voff]
    a1, n1 = meta[table, 5], meta[table, 6]
    i1, t1 = locate(axes[a1:a1 + n1], x1, meta[table, 7], limits[table, 2], limits[table, 3])
    j1 = 1 if n1 > 1 else 0
    j0 = 1 if n0 > 1 else 0
    if ndim == 2:
        b = voff + i0 * n1 + i1
        lo = (1.0 - t1) * values[b] + t1 * values[b + j1]
        hi = (1.0 - t1) * values[b + j0 * n1] + t1 * values[b + j0 * n1 + j1]
        return (1.0 - t0) * lo + t0 * hi
    a2, n2 = meta[table, 8], meta[table, 9]
    i2, t2 = locate(axes[a2:a2 + n2], x2, meta[table, 10], limits[table, 4], limits[table, 5])
    j2 = 1 if n2 > 1 else 0
    s1 = n2
    s0 = n1 * n2
    b = voff + i0 * s0 + i1 * s1 + i2
    v00 = (1.0 - t2) * values[b] + t2 * values[b + j2]
    v01 = (1.0 - t2) * values[b + j1 * s1] + t2 * values[b + j1 * s1 + j2]
    v10 = (1.0 - t2) * values[b + j0 * s0] + t2 * values[b + j0 * s0 + j2]
    v11 = (1.0 - t2) * values[b + j0 * s0 + j1 * s1] + t2 * values[b + j0 * s0 + j1 * s1 + j2]
    lo = (1.0 - t1) * v00 + t1 * v01
    hi = (1.0 - t1) * v10 + t1 * v11
    return (1.0 - t0) * lo + t0 * hi


@njit(cache=True)
def mass_lookup(mass_table, mass):
    """Centre of gravity x [m] and Ixx, Iyy, Izz [kg m^2] at ``mass`` (eq 7.2, clamped to the table)."""
    grid = mass_table[:, 0]
    i, t = locate(grid, mass, CLAMP, 0.0, 0.0)
    out = np.empty(4)
    for k in range(4):
        out[k] = (1.0 - t) * mass_table[i, k + 1] + t * mass_table[i + 1, k + 1]
    return out


def node_derivative(grid: np.ndarray, values: np.ndarray, axis: int) -> np.ndarray:
    """dv/dx at the nodes along ``axis``: forward (first), central (inner), backward (last), eqs 7.5-7.7."""
    v = np.moveaxis(values, axis, -1)
    d = np.empty_like(v)
    n = grid.shape[0]
    if n < 2:
        return np.zeros_like(values)
    d[..., 0] = (v[..., 1] - v[..., 0]) / (grid[1] - grid[0])
    d[..., -1] = (v[..., -1] - v[..., -2]) / (grid[-1] - grid[-2])
    if n > 2:
        d[..., 1:-1] = (v[..., 2:] - v[..., :-2]) / (grid[2:] - grid[:-2])
    return np.moveaxis(d, -1, axis)


# ----------------------------------------------------------------------------- loading

@dataclass
class GridTable:
    """One table on a regular grid (SI axes)."""

    name: str
    axis_names: tuple
    grids: list
    values: np.ndarray
    source: str = ""

    def lookup(self, *coords):
        """Interpolated value at SI coordinates (slow Python path, for inspection and tests)."""
        bank = TableBank.from_tables({self.name: self}, derivatives=())
        return bank.lookup(self.name, *coords)


def _read_csv_rows(path: Path, required: tuple):
    import csv

    if not path.exists():
        raise TableError(f"missing table file {path}")
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames or []
        missing = [c for c in required if c not in header]
        if missing:
            raise TableError(f"{path}: missing column(s) {missing}; header is {header}")
        rows = []
        for lineno, row in enumerate(reader, start=2):
            try:
                rows.append([float(row[c]) for c in required])
            except (TypeError, ValueError):
                raise TableError(f"{path}, row {lineno}: non-numeric value in {[row.get(c) for c in required]}") from None
            if not np.all(np.isfinite(rows[-1])):
                raise TableError(f"{path}, row {lineno}: NaN or infinite value")
    if not rows:
        raise TableError(f"{path}: no data rows")
    return np.array(rows)


def _complete_ragged_grid(values, grids, path, columns):
    """Complete a table whose curves were digitized at their own abscissae onto the union grid.

    The TM plots each curve with its own markers (the engine figures place the equivalence-ratio
    points differently in every Mach panel, and a legend may differ between panels). Along the
    innermost axis (the abscissa of the plot) each curve is the piecewise-linear line through its
    markers, so resampling it at the union of the abscissae is exact inside its range; beyond its
    last marker it is held constant (the clamping rule of thesis Table 4.4). Along the middle axis
    (the legend: deflection or dynamic pressure) a missing curve is interpolated linearly between
    the neighbouring curves of the same panel, never extrapolated. Anything still missing (a
    panel, or a curve outside the legend range of its panel) is an error.
    """
    values = values.copy()
    ndim = values.ndim

    def fill_along(axis, extrapolate):
        moved = np.moveaxis(values, axis, -1)
        lines = moved.reshape(-1, moved.shape[-1])
        grid = grids[axis]
        for line in lines:
            known = ~np.isnan(line)
            if known.all() or not known.any():
                continue
            x, y = grid[known], line[known]
            missing = ~known
            inside = (grid >= x.min()) & (grid <= x.max())
            target = missing if extrapolate else missing & inside
            line[target] = np.interp(grid[target], x, y)
        return np.moveaxis(lines.reshape(moved.shape), -1, axis)

    values = fill_along(ndim - 1, extrapolate=True)
    if ndim >= 2 and np.isnan(values).any():
        values = fill_along(ndim - 2, extrapolate=False)
    if np.isnan(values).any():
        miss = np.unravel_index(int(np.flatnonzero(np.isnan(values.ravel()))[0]), values.shape)
        point = {columns[k]: float(grids[k][miss[k]]) for k in range(ndim)}
        raise TableError(f"{path}: incomplete grid, no value at {point} ({int(np.isnan(values).sum())} missing) "
                         "and none can be read along its curve or between its neighbouring curves")
    return values


def load_grid_table(name: str, table_dir: Path | str = DEFAULT_TABLE_DIR) -> GridTable:
    """Read ``tables/<name>.csv`` onto its regular grid; the grid must be complete."""
    if name not in TABLE_AXES:
        raise TableError(f"unknown table {name!r}; known tables: {sorted(TABLE_AXES)}")
    path = Path(table_dir) / f"{name}.csv"
    axes = TABLE_AXES[name]
    columns = tuple(AXIS_RULES[a][0] for a in axes) + ("value",)
    data = _read_csv_rows(path, columns)
    grids = [np.unique(data[:, k]) for k in range(len(axes))]
    shape = tuple(len(g) for g in grids)
    values = np.full(shape, np.nan)
    index = tuple(np.searchsorted(g, data[:, k]) for k, g in enumerate(grids))
    flat = np.ravel_multi_index(index, shape)
    counts = np.bincount(flat, minlength=values.size)
    if np.any(counts > 1):
        dup = int(np.flatnonzero(counts[flat] > 1)[0])
        raise TableError(f"{path}, row {dup + 2}: duplicate grid point {dict(zip(columns, data[dup]))}")
    values.ravel()[flat] = data[:, -1]
    if np.isnan(values).any():
        values = _complete_ragged_grid(values, grids, path, columns)
    si_grids = [g * AXIS_RULES[a][1] for g, a in zip(grids, axes)]
    return GridTable(name, axes, si_grids, values, source=str(path))


def load_mass_properties(table_dir: Path | str = DEFAULT_TABLE_DIR) -> np.ndarray:
    """mass_properties.csv as an array with columns mass [kg], x_cg [m], Ixx, Iyy, Izz [kg m^2]."""
    path = Path(table_dir) / "mass_properties.csv"
    data = _read_csv_rows(path, MASS_COLUMNS)
    order = np.argsort(data[:, 0])
    data = data[order]
    if np.any(np.diff(data[:, 0]) <= 0):
        raise TableError(f"{path}: mass_kg must be strictly increasing without duplicates")
    return np.ascontiguousarray(data)


@dataclass
class TableBank:
    """All tables in flat arrays for the compiled kernels.

    ``ids`` maps a table name (or ``d<table>/d<axis>``) to its row in ``meta``.
    """

    ids: dict
    meta: np.ndarray
    axes: np.ndarray
    limits: np.ndarray
    values: np.ndarray
    tables: dict = field(default_factory=dict)

    @classmethod
    def from_tables(cls, tables: dict, derivatives=DERIVATIVES):
        entries = dict(tables)
        for tname, axis in derivatives:
            if tname not in tables:
                continue
            t = tables[tname]
            k = t.axis_names.index(axis)
            entries[derivative_name(tname, axis)] = GridTable(
                derivative_name(tname, axis), t.axis_names, t.grids, node_derivative(t.grids[k], t.values, k), t.source)
        ids, meta, limits, axes_chunks, value_chunks = {}, [], [], [], []
        aoff = voff = 0
        for i, (name, t) in enumerate(entries.items()):
            ids[name] = i
            row = [len(t.axis_names), voff] + [0] * 9
            lim = [0.0] * 6
            for d, (axis, g) in enumerate(zip(t.axis_names, t.grids)):
                _, _, mode, lo, hi = AXIS_RULES[axis]
                row[2 + 3 * d: 5 + 3 * d] = [aoff, len(g), mode]
                lim[2 * d: 2 * d + 2] = [lo, hi]
                axes_chunks.append(np.asarray(g, dtype=float))
                aoff += len(g)
            meta.append(row)
            limits.append(lim)
            value_chunks.append(np.ascontiguousarray(t.values, dtype=float).ravel())
            voff += t.values.size
        return cls(ids, np.array(meta, dtype=np.int64).reshape(-1, META_WIDTH),
                   np.concatenate(axes_chunks) if axes_chunks else np.zeros(0),
                   np.array(limits, dtype=float).reshape(-1, 6),
                   np.concatenate(value_chunks) if value_chunks else np.zeros(0), entries)

    def lookup(self, name: str, x0=0.0, x1=0.0, x2=0.0) -> float:
        if name not in self.ids:
            raise KeyError(f"table {name!r} is not in the bank; available: {sorted(self.ids)}")
        return bank_lookup(self.meta, self.axes, self.limits, self.values, self.ids[name], float(x0), float(x1), float(x2))


def table_ids(bank, names, what="tables") -> np.ndarray:
    """Bank ids of ``names`` in that order (the id vectors the kernels index); names every missing table."""
    missing = [n for n in names if n not in bank.ids]
    if missing:
        raise KeyError(f"the table bank lacks {what} {missing}")
    return np.array([bank.ids[n] for n in names], dtype=np.int64)


def load_bank(table_dir: Path | str = DEFAULT_TABLE_DIR, names=None) -> TableBank:
    """Load every gridded table (or ``names``) and its derivative tables into one bank."""
    names = list(TABLE_AXES) if names is None else list(names)
    return TableBank.from_tables({n: load_grid_table(n, table_dir) for n in names})


def save_grid_table(table: GridTable, table_dir: Path | str) -> Path:
    """Write ``table`` as ``<table_dir>/<name>.csv`` in the long format the loader reads (for modified vehicles)."""
    columns = [AXIS_RULES[a][0] for a in table.axis_names]
    factors = [AXIS_RULES[a][1] for a in table.axis_names]
    mesh = np.meshgrid(*[g / f for g, f in zip(table.grids, factors)], indexing="ij")
    rows = np.column_stack([m.ravel() for m in mesh] + [table.values.ravel()])
    path = Path(table_dir) / f"{table.name}.csv"
    header = ",".join(columns + ["value"])
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.12g")
    return path
