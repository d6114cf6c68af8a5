"""Every command of the README runs and writes what the README says (on the TM data).

Each README command line is listed in COMMANDS with the settings its test adds (``--out`` folders
are moved into a temporary folder). The default suite runs the quick ones with short durations;
the slow suite runs the rest, the thesis-scale optimisations with the smaller settings below.
A README command without an entry here fails ``test_every_readme_command_has_a_test``.
"""

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
SETUP = 'python -m pip install -e ".[test]"'
TEST_COMMANDS = ["python -m pytest -q", "python -m pytest -q -m slow"]

ORBIT = ("python -m nasp_drake.simulate --scenario nominal --decision-vector examples/decision_t0_0_reaches_orbit.json "
         "--out runs/orbit")
NOMINAL = "python -m nasp_drake.simulate --scenario nominal --out runs/nominal"
LATERAL = ("python -m nasp_drake.simulate --scenario lateral --launch-time 3600 --delta-i0 20 --steepness 3 --x-half 0.7 "
           "--out runs/lat")
COAST = "python -m nasp_drake.simulate --scenario coast --out runs/coast"
DIAGRAM = "python -m nasp_drake.diagram --out diagrams/"
BENCHMARKS = "python -m nasp_drake.benchmarks"
SWEEP = ("python -m sensitivity.sweep --param elevon_bias --decision-vector examples/decision_t0_0_reaches_orbit.json "
         "--out runs/elevon")
DIGITIZE = "python tables/digitize/build.py && python tables/digitize/report.py"
CACHE = "python -m nasp_drake.cache"
CONTINUITY = "python -m nasp_drake.measure.continuity --launch-time 0 3600"
QUICK = "python -m nasp_drake.optimize --out runs/quick --population 16 --generations 3 --algorithm moead_gen --overwrite"
THESIS = "python -m nasp_drake.optimize --out runs/thesis --population 300 --generations 500 --seeds 100 200 300"
WINDOW = ("python -m nasp_drake.optimize --out runs/window --lateral --population 300 --generations 500 "
          "--mock-decision-vector examples/decision_t0_0_reaches_orbit.json --launch-time "
          "-7200 -3600 -1800 -1200 -600 0 600 1200 1800 3600 7200")
REFINE = "python -m nasp_drake.refine runs/window --sobol 256 --local 3 --accuracy 0.02"
REPORT = "python -m nasp_drake.report runs/window"
RESUME = "python -m nasp_drake.optimize --resume runs/thesis"

#: smaller settings of the thesis-scale commands (appended; argparse keeps the last value of a flag)
THESIS_SMALL = ["--population", "16", "--generations", "1", "--seeds", "100"]
WINDOW_SMALL = ["--launch-time", "600", "--population", "16", "--generations", "1"]

COMMANDS = {ORBIT, NOMINAL, LATERAL, COAST, DIAGRAM, BENCHMARKS, SWEEP, DIGITIZE, CACHE, QUICK, THESIS, WINDOW,
            RESUME, REFINE, REPORT, CONTINUITY}


def readme_command_lines() -> list[str]:
    """The shell lines of the README's plain code blocks, comments dropped."""
    lines, fence = [], None
    for line in README.splitlines():
        if line.startswith("```"):
            fence = line[3:].strip() if fence is None else None  # an opening fence names its language, if any
            continue
        if fence == "":
            line = re.split(r"\s{2,}#", line)[0].strip()
            if line:
                lines.append(line)
    return lines


def test_every_readme_command_has_a_test():
    lines = readme_command_lines()
    assert sorted(lines) == sorted({SETUP, *TEST_COMMANDS} | COMMANDS)


def test_ci_runs_the_readme_setup_and_both_test_commands():
    ci = [line.strip() for line in (REPO / ".ci" / "run").read_text().splitlines()
          if line.strip() and not line.lstrip().startswith("#")]
    assert SETUP in ci
    runs = [line for line in ci if line.startswith("python -m pytest")]
    assert runs == TEST_COMMANDS
    assert ci.index(SETUP) < ci.index(TEST_COMMANDS[0])


def _run(command: str, tmp_path: Path, extra=(), cwd=REPO, env=None, timeout=1500):
    """Run a README command with its out folders moved under ``tmp_path`` and ``extra`` appended."""
    args = []
    for arg in shlex.split(command):
        if arg.startswith(("runs/", "diagrams/")):
            arg = str(tmp_path / arg)
        args.append(arg)
    assert args[0] == "python"
    proc = subprocess.run([sys.executable, *args[1:], *extra], cwd=cwd, capture_output=True, text=True,
                          env=env or os.environ.copy(), timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def _summary(tmp_path, name):
    folder = tmp_path / "runs" / name
    for f in ("trajectory.csv", "summary.json", "run.json"):
        assert (folder / f).is_file(), f
    return json.loads((folder / "summary.json").read_text()), json.loads((folder / "run.json").read_text())


def _readme_payload_kg() -> float:
    """The payload the README gives for the example vector."""
    return float(re.search(r"decision_t0_0_reaches_orbit.json` is one \(payload (\d+) kg", README).group(1))


# ------------------------------------------------------------------ default suite: quick settings


def test_orbit_example_reaches_orbit_with_the_readme_payload_fast_path(tmp_path):
    _run(ORBIT, tmp_path, ["--path", "fast", "--quiet"])
    summary, run = _summary(tmp_path, "orbit")
    assert summary["termination_reason"] == "target_altitude_reached"
    assert summary["objectives"]["payload_kg"] == pytest.approx(_readme_payload_kg(), abs=1.0)
    assert summary["maxima"]["dynamic_pressure_pa"] <= 95e3 * 1.02 and summary["maxima"]["heat_flux_wm2"] <= 8e6 * 1.02
    assert run["path"] == "fast" and run["mass_preset"]["name"] == "thesis-ch8"


@pytest.mark.parametrize("command,name", [(NOMINAL, "nominal"), (LATERAL, "lat")])
def test_ascent_commands_with_a_short_duration(tmp_path, command, name):
    _run(command, tmp_path, ["--duration", "20", "--quiet"])
    summary, run = _summary(tmp_path, name)
    assert summary["termination_reason"] == "time_limit" and summary["time_s"] == pytest.approx(20.0)
    assert run["path"] == "drake" and run["scenario"]["duration_s"] == 20.0


def test_coast_command_with_a_short_duration(tmp_path):
    _run(COAST, tmp_path, ["--duration", "20", "--quiet"])
    summary, _ = _summary(tmp_path, "coast")
    assert summary["termination_reason"] == "duration_reached"
    assert summary["kepler"]["eccentricity"] < 1e-3  # circular but for the short-period J2 terms of the osculating e


def test_diagram_command(tmp_path):
    proc = _run(DIAGRAM, tmp_path)
    for name in ("nasp_ascent", "nasp_open_loop"):
        dot = (tmp_path / "diagrams" / f"{name}.dot").read_text()
        assert dot.lstrip().startswith("digraph") and "vehicle_plant" in dot
        assert str(tmp_path / "diagrams" / f"{name}.dot") in proc.stdout


def test_digitize_commands_rebuild_the_committed_tables(tmp_path):
    copy = tmp_path / "repo"
    (copy / "tables").mkdir(parents=True)
    shutil.copytree(REPO / "tables" / "digitize", copy / "tables" / "digitize",
                    ignore=shutil.ignore_patterns("work", "__pycache__"))
    shutil.copy(REPO / "tables" / "README.md", copy / "tables" / "README.md")
    build, report = DIGITIZE.split(" && ")
    _run(build, tmp_path, cwd=copy)
    _run(report, tmp_path, cwd=copy)
    built = sorted(p.name for p in (copy / "tables").glob("*.csv"))
    committed = sorted(p.name for p in (REPO / "tables").glob("*.csv"))
    assert set(committed) - set(built) == {"geometry.csv"}  # written by hand from TM Table I
    for name in built:
        assert (copy / "tables" / name).read_bytes() == (REPO / "tables" / name).read_bytes(), name
    assert (copy / "tables" / "README.md").read_text() == (REPO / "tables" / "README.md").read_text()


def test_cache_command_removes_the_compiled_kernels(tmp_path):
    stale = tmp_path / "numba-0123456789abcdef" / "x"
    stale.mkdir(parents=True)
    (stale / "k.f-1.py311.nbi").write_bytes(b"")
    (stale / "k.f-1.py311.1.nbc").write_bytes(b"")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["NASP_DRAKE_CACHE"] = str(tmp_path)
    proc = _run(CACHE, tmp_path, env=env)
    assert "removed" in proc.stdout and list(stale.iterdir()) == []
    where = _run(CACHE, tmp_path, ["--where"], env=env)
    assert where.stdout.strip().startswith(str(tmp_path / "numba-"))


# ------------------------------------------------------------------ slow suite: as written or smaller


@pytest.mark.slow
def test_orbit_example_as_written_drake_path_equals_the_fast_path(tmp_path):
    _run(ORBIT, tmp_path, ["--quiet"])
    drake, run = _summary(tmp_path, "orbit")
    assert run["path"] == "drake" and drake["termination_reason"] == "target_altitude_reached"
    fast_dir = tmp_path / "fast"
    _run(ORBIT.replace("runs/orbit", "runs/orbit_fast"), fast_dir, ["--path", "fast", "--quiet"])
    fast, _ = _summary(fast_dir, "orbit_fast")
    assert drake["final_state"] == pytest.approx(fast["final_state"], rel=1e-9, abs=1e-9)
    assert drake["objectives"]["payload_kg"] == pytest.approx(fast["objectives"]["payload_kg"], rel=1e-9)
    import pandas as pd
    a = pd.read_csv(tmp_path / "runs" / "orbit" / "trajectory.csv")
    b = pd.read_csv(fast_dir / "runs" / "orbit_fast" / "trajectory.csv")
    assert list(a.columns) == list(b.columns) and len(a) == len(b) and (a["phase"] == b["phase"]).all()
    numeric = a.columns.drop("phase")
    assert ((a[numeric] - b[numeric]).abs() <= 1e-6 * (1.0 + b[numeric].abs())).all().all()


@pytest.mark.slow
def test_nominal_as_written_does_not_reach_orbit(tmp_path):
    """The README: the centre of Table 8.13 does not reach orbit on our data."""
    _run(NOMINAL, tmp_path, ["--quiet"])
    summary, _ = _summary(tmp_path, "nominal")
    assert summary["termination_reason"] != "target_altitude_reached"


@pytest.mark.slow
def test_lateral_and_coast_as_written(tmp_path):
    _run(LATERAL, tmp_path, ["--quiet"])
    summary, run = _summary(tmp_path, "lat")
    assert run["decision"]["delta_i0_deg"] == 20.0 and summary["termination_reason"] != "running"
    _run(COAST, tmp_path, ["--quiet"])
    summary, _ = _summary(tmp_path, "coast")
    assert summary["termination_reason"] == "duration_reached" and summary["time_s"] == pytest.approx(1000.0)


@pytest.mark.slow
def test_benchmarks_command_with_a_small_batch(tmp_path):
    proc = _run(BENCHMARKS, tmp_path, ["--batch", "8", "--skip-drake"])
    out = proc.stdout
    assert "run 1/3: fast path" in out and "(target_altitude_reached" in out  # the example reaches orbit
    assert "fast path, s per ascent (min)" in out and "floor (bare RK4 + fused lookups)" in out
    assert "plant floor (RK4 + post-step, no G&C)" in out and "fast / plant floor = " in out
    assert "batch of 8, ascents per s" in out and "Drake path, s per ascent                     skipped" in out


@pytest.mark.slow
def test_sweep_command_as_written(tmp_path):
    _run(SWEEP, tmp_path, ["--quiet"])
    out = tmp_path / "runs" / "elevon"
    assert (out / "run.json").is_file() and any(out.iterdir())


@pytest.mark.slow
def test_quick_optimisation_as_written(tmp_path):
    _run(QUICK, tmp_path, ["--quiet"])
    seed = tmp_path / "runs" / "quick" / "t0_0s" / "seed_100"
    assert (seed / "run.json").is_file()


@pytest.mark.slow
def test_thesis_optimisation_smaller_then_resumed(tmp_path):
    _run(THESIS, tmp_path, THESIS_SMALL + ["--quiet"])
    seed = tmp_path / "runs" / "thesis" / "t0_0s" / "seed_100"
    assert (seed / "run.json").is_file()
    _run(RESUME, tmp_path, ["--quiet"])
    assert (seed / "run.json").is_file()


@pytest.mark.slow
def test_window_optimisation_smaller_refined_and_reported(tmp_path):
    import pandas as pd

    _run(WINDOW, tmp_path, WINDOW_SMALL + ["--quiet"])
    campaign = tmp_path / "runs" / "window"
    assert sorted(p.name for p in campaign.glob("t0_*")) == ["t0_600s"]  # the last --launch-time wins
    # the refinement and the report of the README, on this small campaign
    _run(REFINE, tmp_path, ["--sobol", "4", "--local", "1", "--local-iterations", "1", "--quiet"])
    run = campaign / "t0_600s" / "seed_100"
    assert (run / "refine_sobol.csv").is_file() and len(pd.read_csv(run / "refine_sobol.csv")) == 4
    _run(REPORT, tmp_path, ["--quiet"])
    report = (campaign / "report" / "report.md").read_text()
    assert "| 600 | 100 | finished | 1 |" in report
    for name in ("payload.csv", "budget.csv", "raan_comparison.csv", "fronts.png", "budget.png"):
        assert (campaign / "report" / name).is_file(), name


@pytest.mark.slow
def test_continuity_command_measures_every_seed_of_the_committed_campaign(tmp_path):
    """On +3600 s only (the README's line flies t0 = 0 too): one row per seed, and its verdict follows the limits."""
    from nasp_drake.measure.continuity import LIMITS

    out = tmp_path / "continuity.json"
    proc = _run(CONTINUITY, tmp_path, ["--launch-time", "3600", "--out", str(out)])
    rows = json.loads(out.read_text())
    assert [r["seed"] for r in rows] == [100, 200, 300] and proc.stdout.count("t0 = 3600 s, seed") == 3
    for r in rows:
        within = all(r["jumps"][w][0] <= limit for w, limit in LIMITS.items())
        assert r["continuous"] == (within and not r["off_orbit_lines"])
        assert all(v >= 0.0 for v, _ in r["jumps"].values())
