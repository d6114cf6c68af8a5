"""python -m nasp_drake.simulate on synthetic vehicle tables: files, columns, mass presets, bad input."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from nasp_drake.model.budget import BUDGET_NAMES

from nasp_drake.model.mission import MASS_PRESETS
from nasp_drake.simulate import main
from nasp_drake.simulation.trajectory import TRAJECTORY_COLUMNS
from nasp_drake.model.vehicle.data import load_vehicle
from synthetic import synthetic_vehicle, write_synthetic_table_dir

CLOSED_LOOP_COLUMNS = ("phase", "gamma_ref_deg", "heading_ref_deg", "alpha_cmd_deg", "bank_cmd_deg",
                       *BUDGET_NAMES)  # the delta-V budget so far (nasp_drake.model.budget)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    return write_synthetic_table_dir(tmp_path_factory.mktemp("tables"))


def test_saved_tables_load_back_identically(tmp_path):
    write_synthetic_table_dir(tmp_path)
    loaded, original = load_vehicle(tmp_path), synthetic_vehicle()
    for name, table in original.bank.tables.items():
        if "/" in name:
            continue
        other = loaded.bank.tables[name]
        for g1, g2 in zip(table.grids, other.grids):
            assert np.allclose(g1, g2, rtol=1e-11)
        assert np.allclose(table.values, other.values, rtol=1e-11, atol=1e-15)


# (scenario, duration, extra flags, termination reason). Coast: a circular orbit runs to its duration.
# The ascents' --duration is their Table 5.11 time limit: 5 s end with time_limit. The unpowered
# glide from 170 m/s on the synthetic tables slows, its path bends down faster than the nose and
# alpha passes 13 deg (Table 5.11) before 5 s.
CASES = [
    ("coast", "20", [], "duration_reached"),
    ("open-loop", "5", [], "alpha_above_maximum"),
    ("nominal", "5", [], "time_limit"),
    ("nominal", "5", ["--path", "fast"], "time_limit"),
    ("lateral", "5", ["--launch-time", "3600", "--delta-i0", "10", "--steepness", "3", "--x-half", "0.6"],
     "time_limit"),
]


@pytest.mark.parametrize("scenario,duration,extra,reason", CASES)
def test_cli_writes_trajectory_summary_and_run(tmp_path, tables, scenario, duration, extra, reason):
    out = tmp_path / "out"
    assert main(["--scenario", scenario, "--out", str(out), "--duration", duration, "--tables", str(tables),
                 "--quiet", "--log-every", "5"] + extra) == 0
    df = pd.read_csv(out / "trajectory.csv")
    ascent = scenario in ("nominal", "lateral")
    assert tuple(df.columns) == TRAJECTORY_COLUMNS + (CLOSED_LOOP_COLUMNS if ascent else ())
    summary = json.loads((out / "summary.json").read_text())
    assert summary["termination_reason"] == reason
    end = float(duration) if reason in ("duration_reached", "time_limit") else summary["time_s"]
    assert 0.0 < end <= float(duration) and summary["time_s"] == pytest.approx(end)
    assert df["t_s"].iloc[-1] == pytest.approx(end)
    rows_every = 5 * 0.1  # --log-every 5 steps of 0.1 s: t = 0, every 0.5 s, and the last step
    off_grid = abs(end / rows_every - round(end / rows_every)) > 1e-9
    assert len(df) == int(end / rows_every + 1e-9) + 1 + int(off_grid)
    assert summary["final_state"]["mass_kg"] == pytest.approx(df["mass_kg"].iloc[-1])
    run = json.loads((out / "run.json").read_text())
    assert run["scenario_name"] == scenario and run["versions"]["drake"] and run["versions"]["numba"]
    assert run["path"] == ("fast" if "fast" in extra else "drake")
    # the default masses are the chapter-8 ones, as every command's
    assert run["mass_preset"] == {"name": "thesis-ch8", "take_off_mass_kg": 133800.0, "empty_mass_kg": 58968.0,
                                  "source": MASS_PRESETS["thesis-ch8"].source}
    assert run["mission"]["target"]["altitude_m"] == 120e3
    assert summary["maxima"]["dynamic_pressure_pa"] == pytest.approx(df["dynamic_pressure_pa"].max(), rel=0.05)
    if ascent:
        obj = summary["objectives"]
        # a run stopped by the time limit below 120 km is failed under the default (strict) rule: the
        # eq 5.14 penalty f1 = f2 = 1 and no payload, so it can never look good to the optimiser
        assert obj["failed"] and obj["f1"] == 1.0 and obj["f2"] == 1.0 and obj["payload_kg"] == 0.0
        assert df["mass_kg"].iloc[0] == 133800.0 and df["mass_kg"].iloc[-1] < 133800.0  # the engine burns
        assert run["decision"]["lateral"] == (scenario == "lateral")
    if scenario == "lateral":
        assert run["decision"]["delta_i0_deg"] == 10.0 and run["scenario"]["launch_time_s"] == 3600.0
        assert df["heading_ref_deg"].iloc[-1] < 42.0  # +10 deg deviation: launch further north than for 45 deg
    if scenario == "coast":
        assert df["altitude_m"].iloc[0] == pytest.approx(400e3, abs=1.0)
        assert df["inclination_deg"].iloc[-1] == pytest.approx(45.0, abs=0.01)
        assert df["mass_kg"].iloc[0] == 58968.0


def test_both_paths_give_the_same_files(tmp_path, tables):
    for path in ("drake", "fast"):
        assert main(["--scenario", "nominal", "--out", str(tmp_path / path), "--duration", "3", "--tables",
                     str(tables), "--quiet", "--path", path]) == 0
    drake = pd.read_csv(tmp_path / "drake" / "trajectory.csv")
    fast = pd.read_csv(tmp_path / "fast" / "trajectory.csv")
    assert list(drake.columns) == list(fast.columns) and len(drake) == len(fast)
    numeric = drake.columns.drop("phase")
    assert np.allclose(drake[numeric], fast[numeric], rtol=1e-9, atol=1e-9)
    s_d = json.loads((tmp_path / "drake" / "summary.json").read_text())
    s_f = json.loads((tmp_path / "fast" / "summary.json").read_text())
    assert s_d["final_state"] == pytest.approx(s_f["final_state"], rel=1e-9)


@pytest.mark.parametrize("preset", sorted(MASS_PRESETS))
def test_mass_preset_sets_take_off_and_empty_mass(tmp_path, tables, preset):
    out = tmp_path / preset
    assert main(["--scenario", "nominal", "--out", str(out), "--duration", "1", "--tables", str(tables), "--quiet",
                 "--path", "fast", "--mass-preset", preset]) == 0
    run = json.loads((out / "run.json").read_text())
    expected = MASS_PRESETS[preset]
    assert run["mass_preset"]["take_off_mass_kg"] == expected.take_off_mass_kg
    assert run["scenario"]["take_off_mass_kg"] == expected.take_off_mass_kg
    assert run["scenario"]["empty_mass_kg"] == expected.empty_mass_kg
    df = pd.read_csv(out / "trajectory.csv")
    assert df["mass_kg"].iloc[0] == expected.take_off_mass_kg
    coast = tmp_path / f"{preset}-coast"
    assert main(["--scenario", "coast", "--out", str(coast), "--duration", "1", "--tables", str(tables), "--quiet",
                 "--mass-preset", preset]) == 0
    assert pd.read_csv(coast / "trajectory.csv")["mass_kg"].iloc[0] == expected.empty_mass_kg


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "nasp_drake.simulate", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd)


def _one_line_error(proc, *fragments):
    """A subprocess run (or _main_error's result) that failed with exit 2 and one line naming ``fragments``."""
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    for fragment in fragments:
        assert fragment in last, last


class _Exit:
    def __init__(self, returncode, stderr):
        self.returncode, self.stderr = returncode, stderr


def _main(capsys, *args):
    """main() in this process (no interpreter start-up): exit code and stderr, as a subprocess would give."""
    capsys.readouterr()
    try:
        code = main([str(a) for a in args])
    except SystemExit as exc:
        code = exc.code
    return _Exit(code, capsys.readouterr().err)


def test_bad_input_exits_2_with_one_line_and_no_traceback_from_the_shell(tmp_path):
    _one_line_error(_cli("--scenario", "coast", "--out", tmp_path / "o", "--tables", tmp_path / "none"),
                    "vehicle table folder", "does not exist", "NASP_DRAKE_TABLES")
    path = tmp_path / "dv.json"
    path.write_text("null")
    _one_line_error(_cli("--scenario", "nominal", "--out", tmp_path / "o", "--decision-vector", path), "got NoneType")


def test_cli_rejects_bad_flags_with_one_line_naming_the_accepted_ones(tmp_path, capsys):
    _one_line_error(_main(capsys, "--scenario", "warp", "--out", tmp_path), "invalid choice: 'warp'", "coast")
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", tmp_path, "--dt", "-0.1"), "expected a positive number")
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", tmp_path, "--duration", "nan"), "expected a positive number")
    _one_line_error(_main(capsys, "--scenario", "nominal", "--out", tmp_path, "--launch-time", "nan"), "finite number")
    _one_line_error(_main(capsys, "--scenario", "nominal", "--out", tmp_path, "--launch-time", "inf"), "finite number")
    _one_line_error(_main(capsys, "--scenario", "nominal", "--out", tmp_path, "--launch-time", "1e12"), "within one day")
    _one_line_error(_main(capsys, "--scenario", "nominal", "--out", tmp_path, "--mass-preset", "heavy"),
                    "invalid choice: 'heavy'", "thesis-ch8")
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", tmp_path, "--path", "fast"), "Drake path only")
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", tmp_path, "--delta-i0", "3"), "nominal and lateral")


def test_cli_rejects_a_missing_tables_folder(tmp_path, capsys):
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", tmp_path / "o", "--tables", tmp_path / "none"),
                    "vehicle table folder", "does not exist", "NASP_DRAKE_TABLES")
    empty = tmp_path / "empty"
    empty.mkdir()
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", tmp_path / "o", "--tables", empty), "missing table file")


@pytest.mark.parametrize("content,fragment", [
    ("42", "got int"), ('"gamma"', "got str"), ("[1, 2]", "got list"), ("null", "got NoneType"),
    ('{"gamma_1_deg": null}', "gamma_1_deg must be a number, got null"),
    ('{"gamma_1_deg": "18"}', 'gamma_1_deg must be a number, got "18"'),
    ('{"lateral": "no"}', "lateral must be true or false"),
    ('{"warp": 1}', "unknown decision parameters ['warp']"),
    ('{"gamma_1_deg": 18}', "missing decision parameters"),
    ("{not json", "cannot read decision vector file"),
])
def test_cli_rejects_bad_decision_vector_files(tmp_path, content, fragment, capsys):
    path = tmp_path / "dv.json"
    path.write_text(content)
    _one_line_error(_main(capsys, "--scenario", "nominal", "--out", tmp_path / "o", "--decision-vector", path), fragment)


def test_cli_rejects_a_missing_decision_vector_file(tmp_path, capsys):
    _one_line_error(_main(capsys, "--scenario", "nominal", "--out", tmp_path / "o", "--decision-vector", tmp_path / "no.json"),
                    "cannot read decision vector file")


def test_cli_rejects_an_out_that_is_a_file_or_read_only(tmp_path, capsys):
    a_file = tmp_path / "taken"
    a_file.write_text("x")
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", a_file), "exists and is not a folder")
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", a_file / "sub"), "cannot create the folder")
    if Path("/proc").is_dir():  # a folder nobody may create entries in, root included
        _one_line_error(_main(capsys, "--scenario", "coast", "--out", "/proc/nasp_drake_out"), "cannot create the folder")
    if os.geteuid() == 0:
        return  # root writes into a mode-0500 folder
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", locked), "not writable")
    _one_line_error(_main(capsys, "--scenario", "coast", "--out", locked / "sub"), "cannot create the folder")
