"""The front of a set of ascents, in one place: which ascents count (feasible), which are not dominated, and
the thesis's three selections (section 8.3.3). Every command that forms or reads a front uses these.

An ascent is *feasible* when it reached the target altitude and is not marked failed (column ``failed``,
the eq 5.14 penalty of outcome.objectives under the campaign's failure rule). Objectives are minimised:
f1 (propellant, eq 5.13) and f2 (orbit accuracy, eq 5.14).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

TARGET_ALTITUDE_REASON = "target_altitude_reached"


def _flag(column: pd.Series) -> np.ndarray:
    """A boolean column as read back from CSV (bools, 0/1, or the strings True/False)."""
    return column.astype(str).str.lower().isin(("true", "1")).to_numpy()


def feasible_mask(table: pd.DataFrame) -> np.ndarray:
    """Rows that reached the target altitude and did not fail (each where recorded: a table of objectives alone,
    without ``termination_reason``, is judged by ``failed``)."""
    if table.empty:
        return np.zeros(0, dtype=bool)
    ok = np.ones(len(table), dtype=bool)
    if "termination_reason" in table.columns:
        ok &= (table["termination_reason"] == TARGET_ALTITUDE_REASON).to_numpy()
    if "failed" in table.columns:
        ok &= ~_flag(table["failed"])
    return ok


def feasible(table: pd.DataFrame) -> pd.DataFrame:
    """The feasible rows of ``table`` (see :func:`feasible_mask`)."""
    return table[feasible_mask(table)] if not table.empty else table


def non_dominated(f: np.ndarray) -> np.ndarray:
    """Boolean mask of the non-dominated rows of an (n, 2) objective array (minimisation)."""
    f = np.asarray(f, dtype=float)
    mask = np.ones(f.shape[0], dtype=bool)
    for i in range(f.shape[0]):
        if (np.all(f <= f[i], axis=1) & np.any(f < f[i], axis=1)).any():
            mask[i] = False
    return mask


def distinct(table: pd.DataFrame, names=None) -> pd.DataFrame:
    """One row per distinct individual: by decision vector, or by objectives where no decision columns exist."""
    cols = [c for c in (names or ()) if c in table] or ["f1", "f2"]
    return table.drop_duplicates(subset=cols)


def pareto_front(table: pd.DataFrame, names=None) -> pd.DataFrame:
    """Distinct, feasible, non-dominated individuals sorted by f1 (then f2): what ``front.csv`` holds."""
    ok = distinct(feasible(table), names)
    if ok.empty:
        return ok
    return ok[non_dominated(ok[["f1", "f2"]].to_numpy())].sort_values(["f1", "f2"], kind="stable")


def knee(front: pd.DataFrame) -> pd.Series:
    """Thesis 8.3.3, the balanced individual: the interior member of ``front`` farthest below the line joining
    its two ends (where more propellant no longer buys accuracy). With fewer than three members there is no
    interior point; the most accurate one (lowest f2) is returned."""
    front = front.sort_values(["f1", "f2"], kind="stable")
    if len(front) < 3:
        return front.sort_values("f2", kind="stable").iloc[0]
    a = front[["f1", "f2"]].to_numpy(dtype=float)
    p, d = a[0], a[-1] - a[0]
    dist = ((a[:, 0] - p[0]) * d[1] - (a[:, 1] - p[1]) * d[0]) / max(float(np.hypot(*d)), 1e-300)
    dist[0] = dist[-1] = -np.inf
    return front.iloc[int(np.argmax(dist))]


def select_individuals(table: pd.DataFrame, names=None) -> dict:
    """Thesis section 8.3.3, among the feasible front: the most efficient (lowest f1), the most accurate
    (lowest f2) and the balanced one (:func:`knee`).

    Returns name -> row for distinct individuals; a name that would repeat an individual already chosen maps
    to that first name (a string): with one point all three are "efficient"; with two, "balanced" is the
    most accurate end.
    """
    front = pareto_front(table, names)
    if front.empty:
        return {}
    out = {"efficient": front.iloc[0], "accurate": front.iloc[-1] if len(front) > 1 else "efficient"}
    out["balanced"] = knee(front) if len(front) >= 3 else ("accurate" if len(front) == 2 else "efficient")
    return out
