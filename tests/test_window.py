"""The launch-window command end to end on a tiny campaign (slow suite: it flies a few hundred ascents)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]

TINY = f"""lateral = true
launch_times = [0.0, 600.0]
population = 8
generations = 1
seeds = [100, 200]
mass_preset = "thesis-ch8"
mock_decision_vector = "{ROOT / 'examples' / 'decision_t0_0_reaches_orbit.json'}"
[window]
sobol = 4
local_budget = 15
inward_budget = 5
"""


@pytest.mark.slow
def test_a_tiny_window_campaign_runs_continues_without_flying_again_and_refuses_other_settings(tmp_path, capsys):
    from nasp_drake.window import main

    config = tmp_path / "w.toml"
    config.write_text(TINY)
    out = tmp_path / "run"
    assert main(["--config", str(config), "--out", str(out), "--quiet"]) == 0
    seeds = pd.read_csv(out / "report" / "seeds.csv")
    assert sorted(zip(seeds["launch_time_s"], seeds["seed"])) == [(0.0, 100), (0.0, 200), (600.0, 100), (600.0, 200)]
    # each seed is its own chain: its own global search (other initial populations) at t0 = 0
    g100 = pd.read_csv(out / "t0_0s" / "seed_100" / "generations" / "gen_0000.csv")
    g200 = pd.read_csv(out / "t0_0s" / "seed_200" / "generations" / "gen_0000.csv")
    assert not g100["gamma_1_deg"].equals(g200["gamma_1_deg"])
    # what is selected is within the tolerances and reached orbit
    ok = seeds.dropna(subset=["exact_orbit_payload_kg"])
    assert (ok["node_error_deg"].abs() <= 0.25).all() and (ok["inclination_error_deg"].abs() <= 0.1).all()
    assert (ok["perigee_km"] >= 119.0).all()
    report = (out / "report" / "report.md").read_text()
    assert "Table 8.15" in report and "Fig 8.26" in report
    flown = seeds["ascents_flown"].sum()
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("t0_*s/seed_*/refine_*.csv")}

    # the same command again: every stage is finished, nothing is flown again
    assert main(["--config", str(config), "--out", str(out), "--quiet"]) == 0
    again = pd.read_csv(out / "report" / "seeds.csv")
    assert again["ascents_flown"].sum() == flown
    assert {p: p.stat().st_mtime_ns for p in out.glob("t0_*s/seed_*/refine_*.csv")} == stamps
    assert len(json.loads((out / "window.json").read_text())["sessions"]) == 2

    # other settings into the same directory: refused, naming what differs
    config.write_text(TINY.replace("sobol = 4", "sobol = 6"))
    assert main(["--config", str(config), "--out", str(out), "--quiet"]) == 2
    assert "window.sobol" in capsys.readouterr().err


@pytest.mark.slow
def test_a_second_outward_pass_and_the_guarded_selection(tmp_path):
    from nasp_drake.campaign.window import WindowSettings, flown_points, within_tolerances
    from nasp_drake.window import main

    config = tmp_path / "w.toml"
    config.write_text(TINY.replace("seeds = [100, 200]", "seeds = [100]") + "outward_budget = 5\nselect_with_guard = true\n")
    out = tmp_path / "run"
    assert main(["--config", str(config), "--out", str(out), "--quiet"]) == 0
    # the second outward pass searched +600 s again (t0 = 0 has no inner neighbour)
    assert (out / "t0_600s" / "seed_100" / "refine_outward.csv").exists()
    assert not (out / "t0_0s" / "seed_100" / "refine_outward.csv").exists()
    seeds = pd.read_csv(out / "report" / "seeds.csv")
    ok = seeds.dropna(subset=["exact_orbit_payload_kg"])
    assert (ok["apogee_margin_km"] >= 1.0).all()  # every selection off the cliff
    guarded = WindowSettings(select_with_guard=True)
    for _, r in ok.iterrows():  # and it is the best guarded ascent its run flew
        table = flown_points(out / f"t0_{r['launch_time_s']:g}s" / "seed_100")
        best = table[within_tolerances(table, guarded)]["exact_orbit_payload_kg"].max()
        assert r["exact_orbit_payload_kg"] == best


@pytest.mark.slow
def test_the_mirror_pass_starts_from_the_opposite_launch_time_with_the_deviation_reversed(tmp_path):
    from nasp_drake.campaign.window import WindowSettings, flown_points, within_tolerances
    from nasp_drake.window import main

    config = tmp_path / "w.toml"
    config.write_text(TINY.replace("seeds = [100, 200]", "seeds = [100]")
                      .replace("launch_times = [0.0, 600.0]", "launch_times = [0.0, 600.0, -600.0]")
                      + "mirror_budget = 6\n")
    out = tmp_path / "run"
    assert main(["--config", str(config), "--out", str(out), "--quiet"]) == 0
    assert not (out / "t0_0s" / "seed_100" / "refine_mirror.csv").exists()  # t0 = 0 is its own mirror
    settings = WindowSettings()
    searched = 0
    for t0 in (600, -600):  # in this order (outward order): +600 s from -600 s as it was before its own mirror search
        here = out / f"t0_{t0}s" / "seed_100"
        table = flown_points(out / f"t0_{-t0}s" / "seed_100")
        if t0 == 600:
            table = table[table["stage"] != "refine_mirror"]
        ok = table[within_tolerances(table, settings)]
        if ok.empty:  # no start where the opposite launch time has no selection
            assert (here / "refine_mirror.none").exists() and not (here / "refine_mirror.csv").exists()
            continue
        opposite = ok.loc[ok["exact_orbit_payload_kg"].idxmax()]
        first = pd.read_csv(here / "refine_mirror.csv").iloc[0]
        # the first ascent flown is the opposite launch time's selection with delta_i0 reversed, the rest the same
        # (to the rounding of the local search's unit box)
        assert opposite["delta_i0_deg"] != 0.0
        assert first["delta_i0_deg"] == pytest.approx(-opposite["delta_i0_deg"], rel=1e-12, abs=1e-12)
        for name in ("gamma_1_deg", "alpha_2_deg", "pull_up_altitude_km", "steepness", "x_half"):
            assert first[name] == pytest.approx(opposite[name], rel=1e-12, abs=1e-12)
        searched += 1
    assert searched >= 1
