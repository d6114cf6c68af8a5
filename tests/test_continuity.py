"""Payload, node error and apogee margin are continuous in the decision vector (the smooth problem a local
optimiser needs): along every coordinate line through a committed selection, decisions 1e-4 of the
parameter's range apart.

What is asserted is the size of a *jump*: a step of a line's first differences away from their median
(a discontinuity of J shows there as J; the smooth slope of the objective does not). Limits: 1 kg of payload,
1e-3 deg of node error, and 100 m of apogee margin (about 0.4 kg: 1 kg of propellant at 450 s changes a
60 t vehicle's speed at 120 km by 0.074 m/s, which moves the apogee by about 240 m). The first differences
themselves are also at most 1 kg except where the line's own slope is steeper (gamma_5 of the t0 = 0
selection: 2.1 kg per 1e-4 of its 0.5 deg range, 42 t per deg). Sources of the jumps the laws remove:
robust laws 13 (engine cut-off), 15 (throttle across the stoichiometric kink) and 16 (pull-up switch inside
the step), docs/control_robustness.md.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from nasp_drake.gnc.decision import Decision
from nasp_drake.simulation.scenario import AscentScenario

#: the launch-window selections of commit 2e152c0 (robust laws 1-16), kept as fixed test cases: the committed
#: campaign in results/launch_window moves on, these ascents do not
ROOT = Path(__file__).resolve().parent / "data" / "launch_window_2e152c0"


def _selection(t0):
    """The report's selection at t0, or (no selection within the tolerances there) the run's most accurate
    feasible ascent (smallest |node error|), from its last generation and refinement points."""
    meta = json.loads((ROOT / f"run_t0_{t0}s.json").read_text())
    names = meta["decision_names"]
    selected = pd.read_csv(ROOT / "selected.csv").query("launch_time_s == @t0")
    if len(selected):
        row = selected.iloc[0]
    else:  # picked from that run's last generation and refinement points (tests/data/.../most_accurate_*.csv)
        row = pd.read_csv(ROOT / f"most_accurate_t0_{t0}s.csv").iloc[0]
    return np.array(row[names], dtype=float), names, AscentScenario.from_record(meta["scenario"]), bool(meta["lateral"])


@pytest.fixture(scope="module")
def vehicle():
    from nasp_drake.model.vehicle.data import load_vehicle
    return load_vehicle()


@pytest.mark.slow
@pytest.mark.parametrize("t0", [0, pytest.param(3600, marks=pytest.mark.xfail(strict=True, reason=(
    "robust law 4's thrust-vector saturation hold engages at a threshold and holds alpha at its value of that "
    "update: along gamma_1 of the +3600 s ascent the hold engages one update apart (2264.6 / 2264.9 s), the "
    "pull-up flies at alpha 2.472 / 2.449 deg, payload steps by 2.5 kg; a hold engaged over a band removes the "
    "step but changes which ascents reach orbit (docs/control_robustness.md, law 16)")))])
def test_payload_node_error_and_apogee_margin_have_no_jumps_along_any_coordinate_line(vehicle, t0):
    from nasp_drake.measure.continuity import LIMITS, check

    x0, names, scenario, lateral = _selection(t0)
    r = check(Decision.from_vector(x0, lateral=lateral), names, scenario, lateral, vehicle)
    assert not r["off_orbit_lines"], r["off_orbit_lines"]  # every point reaches 120 km unfailed
    for what, limit in LIMITS.items():
        assert r["jumps"][what][0] <= limit, (what, r["jumps"][what])
    assert r["continuous"]
    # first differences within the same limits wherever the line's own slope allows it
    assert len(r["steep_lines"]) <= 2, r["steep_lines"]
