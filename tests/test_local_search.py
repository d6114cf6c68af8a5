"""The local search on the smooth problem and the launch-window campaign's bookkeeping (no ascents flown: the
optimisers are run on an analytic stand-in of the ascent whose optimum is known)."""

from __future__ import annotations

import types

import numpy as np
import pandas as pd
import pytest

from nasp_drake.campaign import local, window, window_report

LIMITS = (95_000.0, 8_000_000.0, 1.0)  # not the vehicle's: round numbers for hand-worked values


def _row(**kw):
    base = {"termination_reason": "target_altitude_reached", "failed": False, "exact_orbit_payload_kg": 5000.0,
            "node_error_deg": 0.0, "inclination_error_deg": 0.0, "apogee_margin_m": 20_000.0,
            "max_dynamic_pressure_pa": 95_000.0, "max_heat_flux_wm2": 8_000_000.0, "max_axial_acceleration_g0": 1.0}
    base.update(kw)
    return base


def test_constraints_by_hand():
    t = local.SmoothTarget(node_tolerance_deg=0.25, inclination_tolerance_deg=0.1, apogee_guard_km=1.0)
    table = pd.DataFrame([_row(node_error_deg=-0.125, inclination_error_deg=0.2, apogee_margin_m=500.0,
                               max_dynamic_pressure_pa=95_000.0 * 1.03)])
    c = local.constraints(table, t, LIMITS)[0]
    assert c[0] == pytest.approx(0.5)  # 1 - 0.125 / 0.25
    assert c[1] == pytest.approx(-1.0)  # 1 - 0.2 / 0.1
    assert c[2] == pytest.approx(-0.05)  # (0.5 km - 1 km) / 10 km
    assert c[3] == pytest.approx(-0.5)  # (1.02 - 1.03) / 0.02
    assert c[4] == pytest.approx(1.0) and c[5] == pytest.approx(1.0)  # at the limit: the 2 % of the strict rule left


def test_a_failed_ascent_scores_worse_than_any_that_reaches_orbit():
    t = local.SmoothTarget()
    reached_far_off = _row(exact_orbit_payload_kg=-20_000.0, node_error_deg=60.0, inclination_error_deg=30.0)
    failed_close = _row(termination_reason="apogee_below_target", failed=True, exact_orbit_payload_kg=0.0,
                        apogee_margin_m=-10.0)
    failed_far = dict(failed_close, apogee_margin_m=-50_000.0)
    m = local.merit(pd.DataFrame([reached_far_off, failed_close, failed_far]), t, LIMITS)
    assert m[0] < m[1] < m[2]  # and the apogee shortfall is a slope toward 120 km


class _Analytic:
    """A stand-in for the ascent: exact-orbit payload a concave quadratic of the decision, node error linear in it,
    so the optimum within the tolerance is known; ascents with apogee margin < 0 fail."""

    def __init__(self, n=4):
        self.names = tuple(f"p{i}" for i in range(n))
        self.lateral = True
        self.scenario = types.SimpleNamespace(settings=types.SimpleNamespace(
            dynamic_pressure_limit=LIMITS[0], heat_flux_limit=LIMITS[1]))
        self.best = np.linspace(0.3, 0.7, n)
        self.calls = 0

    def __call__(self, problem, points):
        points = np.atleast_2d(points)
        self.calls += len(points)
        d = points - self.best
        payload = 6000.0 - 20_000.0 * (d ** 2).sum(axis=1) - 3000.0 * d[:, 0]
        node = 4.0 * d[:, 1] + 0.5  # the unconstrained optimum misses the node by 0.5 deg
        margin = 30_000.0 - 1e5 * np.maximum(d[:, 2], 0.0)
        reached = margin >= 0.0
        rows = []
        for x, p, nd, mg, ok in zip(points, payload, node, margin, reached):
            rows.append({**dict(zip(self.names, x)), **_row(
                exact_orbit_payload_kg=p if ok else 0.0, node_error_deg=nd, apogee_margin_m=mg,
                termination_reason="target_altitude_reached" if ok else "apogee_below_target", failed=not ok)})
        return pd.DataFrame(rows)


@pytest.mark.parametrize("method", ["slsqp", "slsqp+compass", "cobyqa", "compass", "cmaes"])
def test_each_method_reaches_the_known_constrained_optimum(method):
    f = _Analytic()
    lower, upper = np.zeros(4), np.ones(4)
    x0 = np.full(4, 0.5)
    r = local.local_search(f, x0, lower, upper, method=method, budget=1500, evaluate=f, seed=3)
    assert r.met
    # the constrained optimum by hand: d0 = -3000 / 40000 (the linear term), d1 at the tolerance edge nearest the
    # quadratic's centre, 4 d1 + 0.5 = 0.25, d2 = d3 = 0
    best = 6000.0 - 20_000.0 * ((0.25 - 0.5) / 4) ** 2 - 20_000.0 * 0.075 ** 2 + 3000.0 * 0.075
    assert r.payload_kg == pytest.approx(best, abs=25.0 if method in ("cmaes", "compass") else 5.0)
    assert r.flown <= 1500 + 2 * 4 + 16  # within the budget plus at most one batch
    assert abs(r.log.loc[r.log["exact_orbit_payload_kg"].idxmax(), "node_error_deg"]) < 0.5 + 1e-9


def test_the_budget_stops_a_search_and_nothing_is_flown_twice():
    f = _Analytic()
    r = local.local_search(f, np.full(4, 0.5), np.zeros(4), np.ones(4), method="compass", budget=20, evaluate=f)
    assert 20 <= r.flown <= 20 + 8
    assert f.calls == r.flown  # the flyer keeps every point: a repeated poll point is not flown again


def test_bad_input_names_the_accepted_values():
    f = _Analytic()
    with pytest.raises(ValueError, match="accepted: slsqp"):
        local.local_search(f, np.full(4, 0.5), np.zeros(4), np.ones(4), method="newton", evaluate=f)
    with pytest.raises(ValueError, match="positive number of ascents"):
        local.local_search(f, np.full(4, 0.5), np.zeros(4), np.ones(4), budget=0, evaluate=f)
    with pytest.raises(ValueError, match="node_tolerance_deg"):
        local.SmoothTarget(node_tolerance_deg=0.0)


def test_the_chain_goes_outward_and_knows_its_neighbours():
    times = (0.0, 600.0, -600.0, 1200.0, -1200.0, 1800.0, -1800.0, 3600.0, -3600.0, 7200.0, -7200.0)
    order = window.outward_order(times)
    assert order == [0.0, 600.0, -600.0, 1200.0, -1200.0, 1800.0, -1800.0, 3600.0, -3600.0, 7200.0, -7200.0]
    assert window.inner_neighbour(600.0, times) == 0.0 and window.inner_neighbour(-3600.0, times) == -1800.0
    assert window.inner_neighbour(0.0, times) is None
    assert window.outer_neighbours(1800.0, times) == [3600.0] and window.outer_neighbours(-7200.0, times) == []
    assert window.outer_neighbours(0.0, times) == [600.0, -600.0]
    # every launch time but 0 is reached from its inner neighbour, which comes earlier in the chain
    for t in order[1:]:
        assert order.index(window.inner_neighbour(t, times)) < order.index(t)


def test_window_config_refusals(tmp_path):
    good = ('lateral = true\nlaunch_times = [0.0, 600.0]\npopulation = 8\ngenerations = 1\nseeds = [1]\n'
            '[window]\nsobol = 4\n')
    path = tmp_path / "w.toml"
    path.write_text(good)
    config, settings = window.load_config(path, out=str(tmp_path / "out"))
    assert settings.sobol == 4 and config.launch_times == (0.0, 600.0)
    for text, message in ((good.replace("sobol = 4", "sobol = -1"), r"sobol = -1 must be a whole number in \[0, "),
                          (good + "local_method = 'newton'\n", "accepted: slsqp"),
                          (good + "speed = 3\n", "unknown \\[window\\] setting"),
                          (good.replace("[0.0, 600.0]", "[600.0]"), "must include 0"),
                          (good.replace("lateral = true", "lateral = false"), "needs lateral = true")):
        path.write_text(text)
        with pytest.raises(window.WindowError, match=message):
            window.load_config(path, out=str(tmp_path / "out"))


def test_seed_agreement_and_the_monotone_check():
    seeds = pd.DataFrame({"launch_time_s": [0.0] * 3 + [3600.0] * 3 + [7200.0] * 3, "seed": [1, 2, 3] * 3,
                          "exact_orbit_payload_kg": [6000, 6100, 6050, 5000, 5400, 5100, 5600, 5500, 5550],
                          "payload_kg": [0] * 9, "payload_thesis_insertion_kg": [0] * 9, "ascents_flown": [10] * 9})
    table = window_report.per_launch_time(seeds).set_index("launch_time_s")
    assert table.loc[0.0, "median_exact_orbit_payload_kg"] == 6050
    assert table.loc[0.0, "seed_spread_kg"] == 100 and table.loc[0.0, "seeds_agree"]  # within 181.5 kg (3 %)
    assert table.loc[3600.0, "seed_spread_kg"] == 400 and not table.loc[3600.0, "seeds_agree"]
    assert window_report.agreement_limit_kg(1000.0) == 150.0
    bad = window_report.monotone_violations(table.reset_index())
    # 3600 -> 7200: the median rises 5100 -> 5550 (450 kg), more than the larger spread there (400 kg)
    assert len(bad) == 1 and "+3600 -> +7200" in bad[0]


def test_the_continuation_predictor_moves_the_lateral_parameters_onto_the_node():
    """An ascent flown at another launch time misses the node: the predictor zeroes it in a few batches, moving
    only delta_i0, b and x_1/2, and keeps the payload the quadratic gives there."""
    names = ("gamma_1_deg", "delta_i0_deg", "steepness", "x_half")

    class Lateral(_Analytic):
        def __call__(self, problem, points):
            points = np.atleast_2d(points)
            self.calls += len(points)
            d = points - 0.5
            node = 30.0 * d[:, 1] + 2.0 * d[:, 3] + 3.0 + 5.0 * d[:, 1] ** 2  # 3 deg off at the start
            payload = 6000.0 - 1000.0 * np.abs(node) - 5000.0 * (d ** 2).sum(axis=1)
            return pd.DataFrame([{**dict(zip(names, x)), **_row(exact_orbit_payload_kg=p, node_error_deg=n)}
                                 for x, p, n in zip(points, payload, node)])

    f = Lateral()
    f.names = names
    flyer = local.Flyer(f, np.zeros(4), np.ones(4), budget=100, evaluate=f)
    u = local.correct_node(flyer, np.full(4, 0.5), names, local.SmoothTarget(), LIMITS)
    row = flyer.fly(u[None, :]).iloc[0]
    assert abs(row["node_error_deg"]) <= 0.125
    assert u[0] == 0.5  # gamma_1 is not a lateral parameter: untouched
    assert flyer.flown <= 1 + 4 * (3 + 2 * 3)


def test_select_with_guard_counts_only_ascents_off_the_apogee_cliff():
    table = pd.DataFrame([_row(exact_orbit_payload_kg=7000.0, apogee_margin_m=400.0),
                          _row(exact_orbit_payload_kg=6990.0, apogee_margin_m=1500.0),
                          _row(exact_orbit_payload_kg=8000.0, node_error_deg=0.3, apogee_margin_m=5000.0)])
    plain = window.WindowSettings()
    guarded = window.WindowSettings(select_with_guard=True, apogee_guard_km=1.0)
    assert window.within_tolerances(table, plain).tolist() == [True, True, False]
    assert window.within_tolerances(table, guarded).tolist() == [False, True, False]
    no_margin = table.drop(columns="apogee_margin_m")
    assert not window.within_tolerances(no_margin, guarded).any()  # unknown margin: not counted


def test_later_settings_at_their_defaults_keep_a_campaign_the_same():
    import dataclasses as dc

    @dc.dataclass
    class Cfg:
        population: int = 8
        out: str = "x"
        quiet: bool = False

    before = window._identity(Cfg(), window.WindowSettings())
    assert "outward_budget" not in before["window"] and "select_with_guard" not in before["window"]
    after = window._identity(Cfg(), window.WindowSettings(outward_budget=100, select_with_guard=True))
    assert after["window"]["outward_budget"] == 100 and after["window"]["select_with_guard"] is True
    assert "out" not in before["config"]
    for bad, message in (({"outward_budget": -1}, r"outward_budget = -1 must be a whole number"),
                         ({"select_with_guard": 1}, "select_with_guard = 1 must be true or false")):
        with pytest.raises(window.WindowError, match=message):
            window.WindowSettings(**bad).check()


def test_the_window_report_gives_the_thesis_knee_of_the_accurate_moead_front(tmp_path):
    # f1 falls as f2 rises; the interior member farthest below the chord is the knee (thesis 8.3.3); the member
    # with f2 > 0.02 and the failed one are not among the accurate front
    rows = [_row(f1=0.90, f2=0.019, payload_kg=7000.0), _row(f1=0.91, f2=0.005, payload_kg=6000.0),
            _row(f1=0.95, f2=0.004, payload_kg=5000.0), _row(f1=0.99, f2=0.0, payload_kg=4000.0),
            _row(f1=0.80, f2=0.5, payload_kg=9000.0), _row(f1=0.85, f2=0.001, payload_kg=8000.0, failed=True)]
    pd.DataFrame(rows).assign(perigee_altitude_m=120e3).to_csv(tmp_path / "front_global.csv", index=False)
    k = window_report.thesis_knee(tmp_path)
    assert k["thesis_knee_payload_kg"] == 6000.0 and k["thesis_knee_f2"] == 0.005 and k["thesis_knee_perigee_km"] == 120.0
    assert window_report.thesis_knee(tmp_path / "nothing") == {}
