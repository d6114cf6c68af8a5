"""A non-editable install carries everything it needs: every package and the vehicle tables."""

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

import nasp_drake
from nasp_drake.model.vehicle.tables import PACKAGED_TABLE_DIR, SOURCE_TABLE_DIR, TABLE_AXES, default_table_dir

REPO = Path(nasp_drake.__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())
#: files the vehicle loader reads besides the gridded tables
OTHER_TABLE_FILES = ("mass_properties.csv", "geometry.csv")


def _package_folders():
    found = []
    for top in ("nasp_drake", "sensitivity"):
        for init in sorted((REPO / top).rglob("__init__.py")):
            found.append(".".join(init.parent.relative_to(REPO).parts))
    return found


def test_every_package_folder_is_listed_in_pyproject():
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    assert set(_package_folders()) <= listed
    assert listed - set(_package_folders()) == {"nasp_drake.vehicle_data"}  # the mapped tables/


def test_the_tables_ship_as_package_data():
    setuptools = PYPROJECT["tool"]["setuptools"]
    assert setuptools["package-dir"] == {"nasp_drake.vehicle_data": "tables"}
    assert "*.csv" in PYPROJECT["tool"]["setuptools"]["package-data"]["nasp_drake.vehicle_data"]
    needed = [f"{name}.csv" for name in TABLE_AXES] + list(OTHER_TABLE_FILES)
    assert [n for n in needed if not (REPO / "tables" / n).is_file()] == []
    assert PACKAGED_TABLE_DIR == Path(nasp_drake.__file__).resolve().parent / "vehicle_data"


def test_table_discovery_order(tmp_path, monkeypatch):
    monkeypatch.delenv("NASP_DRAKE_TABLES", raising=False)
    assert default_table_dir() == SOURCE_TABLE_DIR  # a source checkout uses its tables/
    monkeypatch.setenv("NASP_DRAKE_TABLES", str(tmp_path))
    assert default_table_dir() == tmp_path


def _build_wheel(out: Path) -> Path:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(out), str(REPO)],
                   check=True, capture_output=True, text=True)
    (wheel,) = out.glob("nasp_drake-*.whl")
    return wheel


@pytest.mark.slow
def test_wheel_lists_every_module_and_table_and_runs_from_another_folder(tmp_path):
    wheel = _build_wheel(tmp_path / "dist")
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = {p.relative_to(REPO).as_posix() for top in ("nasp_drake", "sensitivity") for p in (REPO / top).rglob("*.py")}
    assert modules - names == set()
    tables = {f"nasp_drake/vehicle_data/{f.name}" for f in (REPO / "tables").glob("*.csv")}
    assert len(tables) >= len(TABLE_AXES) + len(OTHER_TABLE_FILES) and tables - names == set()
    assert "nasp_drake/data/us76_upper.npz" in names
    assert not any("digitize" in n for n in names)  # the table tools stay in the repository
    # install it (its dependencies from this interpreter) and run simulate from an unrelated folder. The new venv
    # sees this interpreter's packages through a .pth line, not --system-site-packages: run from a venv (as the
    # README's set-up makes one), the latter would give the base interpreter's packages, without numba. A path
    # added by a .pth line has its own .pth files ignored, so the editable install of this checkout stays out.
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    import site
    import sysconfig
    own = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                         capture_output=True, text=True, check=True).stdout.strip()
    parents = [p for p in dict.fromkeys(site.getsitepackages() + [sysconfig.get_paths()["purelib"]]) if p != own]
    (Path(own) / "_parent_packages.pth").write_text("\n".join(parents) + "\n")
    subprocess.run([python, "-m", "pip", "install", "--no-deps", "--quiet", str(wheel)], check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("NASP_DRAKE_TABLES", "NUMBA_CACHE_DIR", "PYTHONPATH")}
    env["NASP_DRAKE_CACHE"] = str(tmp_path / "numba")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    proc = subprocess.run([python, "-m", "nasp_drake.simulate", "--scenario", "coast", "--duration", "1", "--out",
                           "run", "--quiet"], cwd=elsewhere, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    import json
    run = json.loads((elsewhere / "run" / "run.json").read_text())
    assert Path(run["tables"]).is_relative_to(venv) and Path(run["tables"]).name == "vehicle_data"
    assert json.loads((elsewhere / "run" / "summary.json").read_text())["termination_reason"] == "duration_reached"
