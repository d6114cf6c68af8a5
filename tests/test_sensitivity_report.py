"""The chapter 9.2 study (sensitivity.report): its thesis table, the density dispersion, the statistics and the
robust search, checked without full ascents."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from nasp_drake.gnc.decision import nominal_decision
from nasp_drake.model.vehicle import model as M
from nasp_drake.model.environment.atmosphere import us76
from nasp_drake.simulation.evaluate import evaluate
from nasp_drake.simulation.scenario import AscentScenario
from sensitivity import catalogue
from sensitivity import report as R
from sensitivity.sweep import wilson_interval
from synthetic import synthetic_vehicle

CAMPAIGN = Path(__file__).resolve().parents[1] / "results" / "launch_window"


def test_the_thesis_table_covers_figs_9_17_to_9_29_with_the_levels_the_text_names():
    figures = {f.figure for f in R.THESIS_FIGURES}
    # Fig 9.22 is the flight-path angle of Fig 9.21's runs (plotted from the altitude family)
    assert {f"9.{i}" for i in range(17, 30)} - {"9.22"} <= figures
    by_param = {f.param: f for f in R.THESIS_FIGURES}
    assert by_param["altitude"].figure == "9.21"
    for f in R.THESIS_FIGURES:
        p = catalogue.get(f.param)
        for v in f.levels:
            p.check(v)
        assert 0.0 not in f.levels and f.finding and f.levels_source
    named = {"initial_speed": -10.0, "heading": 1.0, "altitude": 1000.0, "elevon_left_bias": 0.1,
             "equivalence_ratio_bias": -0.1}
    for param, level in named.items():
        assert level in by_param[param].levels, param
    assert set(by_param["pull_up_altitude"].levels) == {-0.1, -0.01, 0.01, 0.1}  # +-10 m and +-100 m, in km
    # the same offsets on the thrust elevation as on the surfaces (section 9.2.2)
    assert by_param["tvc_bias"].levels == by_param["elevon_left_bias"].levels


def test_every_decision_parameter_has_a_finite_difference_step_and_a_perturbation():
    from nasp_drake.gnc.decision import Decision
    fields = {f.name for f in dataclasses.fields(Decision)} - {"lateral"}
    d = nominal_decision()
    changed = set()
    for name, h in R.FD_STEPS.items():
        s, d2 = catalogue.get(name).apply(AscentScenario(), d, h)
        assert s == AscentScenario()
        diff = [f for f in fields if getattr(d2, f) != getattr(d, f)]
        assert len(diff) == 1 and getattr(d2, diff[0]) == pytest.approx(getattr(d, diff[0]) + h)
        changed |= set(diff)
    assert changed == fields


def test_density_at_level_zero_is_the_unperturbed_scenario_and_run():
    scenario = AscentScenario(duration_s=8.0)
    s, d = catalogue.get("density").apply(scenario, nominal_decision(), 0.0)
    assert s == scenario and d == nominal_decision()
    vehicle = synthetic_vehicle()
    assert np.array_equal(evaluate(d, s, vehicle).final_state, evaluate(nominal_decision(), scenario, vehicle).final_state)


def test_density_scales_the_density_and_pressure_the_plant_and_gnc_read():
    s, _ = catalogue.get("density").apply(AscentScenario(), nominal_decision(), 5.0)
    assert s.density_scale == pytest.approx(1.05)
    vehicle = synthetic_vehicle()
    state = s.initial_vector(nominal_decision())
    state[M.X_POSITION:M.X_POSITION + 3] *= (6371000.0 + 30000.0) / np.linalg.norm(state[M.X_POSITION:M.X_POSITION + 3])
    env_nominal, env_dense = np.empty(M.E_SIZE), np.empty(M.E_SIZE)
    M.environment_kernel(state, AscentScenario().params(vehicle, nominal_decision()), env_nominal)
    M.environment_kernel(state, s.params(vehicle, nominal_decision()), env_dense)
    ref = us76(env_nominal[M.E_ALTITUDE])
    assert env_nominal[M.E_DENSITY] == pytest.approx(ref.density, rel=1e-9)
    assert env_dense[M.E_DENSITY] == pytest.approx(1.05 * env_nominal[M.E_DENSITY], rel=1e-15)
    assert env_dense[M.E_PRESSURE] == pytest.approx(1.05 * env_nominal[M.E_PRESSURE], rel=1e-15)
    assert env_dense[M.E_TEMPERATURE] == env_nominal[M.E_TEMPERATURE]
    assert env_dense[M.E_SPEED_OF_SOUND] == env_nominal[M.E_SPEED_OF_SOUND]
    # a denser atmosphere changes a short ascent; the scale survives the scenario's record
    vehicle_run = evaluate(nominal_decision(), dataclasses.replace(s, duration_s=8.0), vehicle)
    assert not np.array_equal(vehicle_run.final_state,
                              evaluate(nominal_decision(), AscentScenario(duration_s=8.0), vehicle).final_state)
    assert AscentScenario.from_record(s.to_record()) == s
    with pytest.raises(ValueError, match="density_scale must be a positive finite factor"):
        AscentScenario(density_scale=0.0)
    with pytest.raises(ValueError, match=r"accepted range \[-50, 100\] percent"):
        catalogue.get("density").check(-60.0)


def test_wilson_interval_on_hand_worked_numbers():
    # 198 of 200, z = 1.96: centre (0.99 + z^2/400) / (1 + z^2/200), half-width z sqrt(p q/n + z^2/4n^2) / (1 + z^2/n)
    z = 1.959963984540054
    centre = (0.99 + z * z / 400) / (1 + z * z / 200)
    half = z * math.sqrt(0.99 * 0.01 / 200 + z * z / 160000) / (1 + z * z / 200)
    assert wilson_interval(198, 200) == pytest.approx((centre - half, centre + half), abs=1e-12)
    assert wilson_interval(198, 200) == pytest.approx((0.96428, 0.99725), abs=1e-5)
    assert wilson_interval(200, 200)[0] == pytest.approx(200 / (200 + z * z))
    assert wilson_interval(0, 10) == pytest.approx((0.0, z * z / (10 + z * z)))


def test_the_robust_criterion_and_the_screening_allowance():
    assert R.passes(198, 200) and R.passes(200, 200) and not R.passes(197, 200)  # 0.985 < 0.99
    assert not R.passes(99, 100, min_wilson_low=0.95)  # p = 0.99 but the lower bound is 0.945
    assert not R.passes(0, 0)
    assert R.screen_allowance(50) == 1 and R.screen_allowance(200) == 3 and R.screen_allowance(10) == 1


def test_robust_search_takes_the_first_candidate_in_payload_order_that_is_confirmed():
    # misses per candidate among the first 50 and among all 200 draws
    misses = {0: (10, 40), 1: (0, 5), 2: (1, 2), 3: (0, 0)}
    calls = []

    def count_reached(indices, n):
        calls.append((tuple(indices), n))
        return [n - (misses[i][0] if n == 50 else misses[i][1]) for i in indices]

    chosen, log = R.robust_search(4, count_reached, 50, 200, batch=2)
    assert chosen == 2  # 0 fails the screening, 1 passes it but misses 5 of 200, 2 misses 2 of 200
    assert calls == [((0, 1), 50), ((1,), 200), ((2, 3), 50), ((2,), 200)]
    assert [r["candidate"] for r in log] == [0, 1, 2]
    assert not log[0]["screen_passed"] and log[1]["screen_passed"] and not log[1]["accepted"] and log[2]["accepted"]
    assert log[2]["probability"] == 0.99 and log[2]["wilson_low"] == pytest.approx(wilson_interval(198, 200)[0])
    none, log = R.robust_search(2, lambda idx, n: [n // 2 for _ in idx], 50, 200)
    assert none is None and len(log) == 2 and not any(r["screen_passed"] for r in log)


def test_the_target_orbit_needs_120_km_no_failure_and_the_tolerances():
    good = {"termination_reason": "target_altitude_reached", "failed": False, "node_error_deg": -0.2497,
            "inclination_error_deg": 0.03}
    assert R.reached_orbit(good)
    assert not R.reached_orbit({**good, "node_error_deg": 0.251})
    assert not R.reached_orbit({**good, "inclination_error_deg": -0.11})
    assert not R.reached_orbit({**good, "failed": True})
    assert not R.reached_orbit({**good, "termination_reason": "apogee_below_target"})
    assert R.reached_orbit({**good, "node_error_deg": 0.3}, node_tolerance_deg=0.5)


def test_dispersions_are_common_random_numbers_within_their_accepted_ranges():
    a, b = R.dispersion_samples(300, 7), R.dispersion_samples(300, 7)
    pd.testing.assert_frame_equal(a, b)
    assert list(a.columns) == [d.param for d in R.DISPERSIONS]
    assert not a.equals(R.dispersion_samples(300, 8))
    for d in R.DISPERSIONS:
        catalogue.get(d.param)
        assert d.kind == "normal" and d.why
        assert abs(a[d.param].mean() - d.a) < 4 * d.b / math.sqrt(300)
        assert 0.8 * d.b < a[d.param].std() < 1.2 * d.b
    assert "density" in a.columns and {"elevon_left_bias", "tvc_bias", "mass", "initial_speed"} <= set(a.columns)


def test_feasible_candidates_filter_deduplicate_and_sort_by_payload(tmp_path):
    d = dataclasses.replace(nominal_decision(), lateral=True, delta_i0_deg=-10.0)
    row = {**{k: v for k, v in dataclasses.asdict(d).items() if k != "lateral"},
           "termination_reason": "target_altitude_reached", "failed": False, "inclination_error_deg": 0.0}
    front = pd.DataFrame([{**row, "payload_kg": 5000.0, "node_error_deg": 0.1},
                          {**row, "gamma_1_deg": 19.0, "payload_kg": 6000.0, "node_error_deg": 0.3},  # node out
                          {**row, "gamma_1_deg": 19.5, "payload_kg": 5500.0, "node_error_deg": -0.2},
                          {**row, "gamma_1_deg": 19.6, "payload_kg": 9000.0, "node_error_deg": 0.0, "failed": True}])
    (tmp_path / "generations").mkdir()
    front.to_csv(tmp_path / "front.csv", index=False)
    front.iloc[[0]].to_csv(tmp_path / "generations" / "gen_0001.csv", index=False)  # a duplicate
    sel = R.Selection(0.0, d, tmp_path, AscentScenario(), "")
    table = R.feasible_candidates(sel, 0.25, 0.1, limit=10)
    assert list(table["payload_kg"]) == [5500.0, 5000.0] and list(table["source"]) == ["front.csv", "front.csv"]
    assert len(R.feasible_candidates(sel, 0.25, 0.1, limit=1)) == 1
    # with the apogee margins: 5000 kg has less payload and apogee margin than 5500 kg but more node room: both stay;
    # with the same node room it is beaten
    front.assign(apogee_margin_m=[3e3, 9e3, 5e3, 9e3]).to_csv(tmp_path / "front.csv", index=False)
    assert list(R.feasible_candidates(sel, 0.25, 0.1, limit=10)["payload_kg"]) == [5500.0, 5000.0]
    front.assign(apogee_margin_m=[3e3, 9e3, 5e3, 9e3]).iloc[:3].assign(node_error_deg=[-0.2, 0.3, -0.2]).to_csv(
        tmp_path / "front.csv", index=False)
    assert list(R.feasible_candidates(sel, 0.25, 0.1, limit=10)["payload_kg"]) == [5500.0]
    assert list(R.feasible_candidates(sel, 0.25, 0.1, limit=10, front_only=False)["payload_kg"]) == [5500.0, 5000.0]
    # every stage of a launch-window run counts, the mirror pass's committed (gzipped) log too
    front.iloc[[0]].assign(gamma_1_deg=19.8, payload_kg=7000.0).to_csv(tmp_path / "refine_mirror.csv.gz", index=False)
    table = R.feasible_candidates(sel, 0.25, 0.1, limit=10, front_only=False)
    assert list(table["payload_kg"]) == [7000.0, 5500.0, 5000.0] and table["source"][0] == "refine_mirror.csv.gz"


def test_feasible_candidates_beyond_the_cap_keep_the_most_payload_and_spread_the_rest_over_the_apogee_margin(tmp_path):
    d = dataclasses.replace(nominal_decision(), lateral=True, delta_i0_deg=-10.0)
    row = {**{k: v for k, v in dataclasses.asdict(d).items() if k != "lateral"},
           "termination_reason": "target_altitude_reached", "failed": False, "inclination_error_deg": 0.0,
           "node_error_deg": 0.0}
    # 40 points on a payload / apogee-margin trade-off (all nondominated): payload falls as the margin grows
    front = pd.DataFrame([{**row, "gamma_1_deg": 18.0 + 0.05 * i, "payload_kg": 7000.0 - 50.0 * i,
                           "apogee_margin_m": 1000.0 + 2000.0 * i} for i in range(40)])
    front.to_csv(tmp_path / "front.csv", index=False)
    sel = R.Selection(0.0, d, tmp_path, AscentScenario(), "")
    table = R.feasible_candidates(sel, 0.25, 0.1, limit=10)
    payloads = list(table["payload_kg"])
    assert len(table) == 10 and payloads == sorted(payloads, reverse=True)
    assert payloads[:5] == [7000.0, 6950.0, 6900.0, 6850.0, 6800.0]  # the five of most payload
    assert table["apogee_margin_m"].max() == 79000.0  # the largest margin is screened too
    assert table["apogee_margin_m"].is_unique
    assert len(R.feasible_candidates(sel, 0.25, 0.1, limit=1)) == 1
    assert list(R.feasible_candidates(sel, 0.25, 0.1, limit=1)["payload_kg"]) == [7000.0]
    assert len(R.feasible_candidates(sel, 0.25, 0.1, limit=40)) == 40


def _refused(capsys, argv, *needles):
    with pytest.raises(SystemExit) as exc:
        R.main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, (needle, err)


@pytest.mark.parametrize("flags,needles", [
    (["--launch-time", "1234"], ("--launch-time 1234", "accepted: ", "-3600", "0")),
    (["--draws", "50"], ("--draws must lie in [200, 20000]", "got 50")),
    (["--screen-draws", "500"], ("--screen-draws must lie in [10, --draws = 200]",)),
    (["--max-candidates", "0"], ("--max-candidates must lie in [1, 1000]",)),
    (["--min-probability", "1.5"], ("--min-probability must lie in [0.5, 1]",)),
    (["--node-tolerance-deg", "0"], ("--node-tolerance-deg must lie in (0, 10] deg",)),
    (["--inclination-tolerance-deg", "nan"], ("--inclination-tolerance-deg must lie in (0, 10] deg",)),
    (["--seed", "-1"], ("--seed must lie in [0, 2^63)",)),
    (["--workers", "0"], ("--workers must be at least 1",)),
    (["--launch-time", "0", "0"], ("lists a launch time twice",)),
])
def test_bad_report_flags_get_one_line(tmp_path, capsys, flags, needles):
    if not (CAMPAIGN / "report").is_dir():
        pytest.skip("the committed launch-window campaign is not in this checkout")
    _refused(capsys, ["--campaign", str(CAMPAIGN), "--out", str(tmp_path / "o"), *flags], *needles)


def test_a_folder_that_is_no_campaign_is_refused(tmp_path, capsys):
    _refused(capsys, ["--campaign", str(tmp_path), "--out", str(tmp_path / "o")], "not a campaign folder",
             "report/ and runs/")


def test_central_differences_are_defined_only_where_both_sides_reach_120_km():
    side = {"termination_reason": "target_altitude_reached", "failed": False, "payload_kg": 100.0,
            "node_error_deg": 0.1, "inclination_error_deg": 0.0, "apogee_margin_m": 10.0}
    hi = {**side, "payload_kg": 104.0, "node_error_deg": 0.3, "apogee_margin_m": 30.0}
    d = R.central_difference(side, hi, 0.5)
    assert d == {"payload_kg": 4.0, "node_error_deg": pytest.approx(0.2), "inclination_error_deg": 0.0,
                 "apogee_margin_m": 20.0}
    missed = {**hi, "termination_reason": "apogee_below_target"}
    assert all(math.isnan(v) for v in R.central_difference(side, missed, 0.5).values())
    assert all(math.isnan(v) for v in R.central_difference(side, {**hi, "failed": True}, 0.5).values())
    assert all(math.isnan(v) for v in R.central_difference(None, hi, 0.5).values())


def _draw_table(margins_km, node=None, reached=None):
    n = len(margins_km)
    return pd.DataFrame({"apogee_margin_m": np.asarray(margins_km, dtype=float) * 1e3,
                         "node_error_deg": np.zeros(n) if node is None else np.asarray(node, dtype=float),
                         "inclination_error_deg": np.zeros(n),
                         "reached_target_altitude": np.ones(n, bool) if reached is None else np.asarray(reached),
                         "failed": np.zeros(n, bool)})


def test_dispersion_losses_are_the_quantile_of_what_the_draws_lose():
    nominal = {"apogee_margin_m": 10e3, "node_error_deg": 0.1, "inclination_error_deg": 0.0}
    draws = _draw_table(np.linspace(10.0, -90.0, 201), node=np.linspace(0.1, 0.3, 201),
                        reached=np.r_[np.ones(101, bool), np.zeros(100, bool)])
    losses = R.dispersion_losses(nominal, draws)
    # apogee: losses 0..100 km over every draw, their 0.995 quantile; node: only the 101 draws that reached 120 km
    assert losses.apogee_km == pytest.approx(99.5)
    assert losses.node_deg == pytest.approx(0.0995 * 1.0, abs=1e-12)
    assert losses.inclination_deg == 0.0
    assert R.dispersion_losses({**nominal, "apogee_margin_m": -200e3}, draws).apogee_km == 0.0  # never negative


def test_refined_target_leaves_room_for_the_losses_and_keeps_a_floor():
    t = R.refined_target(R.Losses(20.0, 0.1, 0.02), (0.25, 0.1), True)
    assert t.apogee_guard_km == pytest.approx(1.0 + R.MARGIN_FACTOR * 20.0)
    assert t.node_tolerance_deg == pytest.approx(0.25 - R.MARGIN_FACTOR * 0.1)
    assert t.inclination_tolerance_deg == pytest.approx(0.1 - R.MARGIN_FACTOR * 0.02)
    big = R.refined_target(R.Losses(500.0, 1.0, 1.0), (0.25, 0.1), True)
    assert big.apogee_guard_km == 100.0 and big.node_tolerance_deg == 0.05 and big.inclination_tolerance_deg == pytest.approx(0.02)


def test_robust_refinement_enlarges_the_margins_until_a_point_is_confirmed():
    # a toy ascent: the point is its apogee margin g [km]; draw j loses base_j * (1 + g / 20) km of it (a point
    # higher up loses more, so the first round's margin, learnt at g = 2, is too small)
    base = np.linspace(0.0, 10.0, 200)

    def outcome(g, n):
        m = g - base[:n] * (1.0 + g / 20.0)
        t = _draw_table(m)
        t["reached_orbit"] = m >= 0.0
        return t

    searched = []

    def search(target, k):
        g = target.apogee_guard_km
        searched.append(g)
        return g, {"apogee_margin_m": g * 1e3, "node_error_deg": 0.0, "inclination_error_deg": 0.0}, {"local_flown": 10}

    start = R.dispersion_losses({"apogee_margin_m": 2e3, "node_error_deg": 0.0, "inclination_error_deg": 0.0},
                                outcome(2.0, 200))
    k, point, log = R.robust_refinement(start, (0.25, 0.1), True, search, outcome, 6, 50, 200)
    assert k is not None and k >= 1 and point == searched[-1]
    assert all(b > a for a, b in zip(searched, searched[1:]))  # each failed round enlarged the guard
    assert log[-1]["accepted"] and log[-1]["probability"] >= 0.99
    assert not any(r.get("accepted") for r in log[:-1])
    # a search that finds nothing ends the refinement
    k, point, log = R.robust_refinement(start, (0.25, 0.1), True, lambda t, k: (None, None, {}), outcome, 3, 50, 200)
    assert k is None and point is None and len(log) == 1


def test_nondominated_keeps_one_point_per_trade_of_payload_against_margin():
    payload = [7500, 7499, 7000, 6000, 6500, 7500]
    apogee = [0.5, 0.4, 20.0, 30.0, 10.0, 0.5]
    room = [0.01, 0.01, 0.2, 0.1, 0.1, 0.02]
    # 1 is beaten by 0 in all three; 4 by 2; 0 by 5 (same payload and apogee, more node room)
    assert R.nondominated(payload, apogee, room).tolist() == [False, False, True, True, False, True]
