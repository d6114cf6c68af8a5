"""numba's on-disk cache is keyed to the kernel sources: an edited kernel can never be loaded stale."""

import os
import subprocess
import sys
from pathlib import Path

import numba

import nasp_drake
from nasp_drake.runtime import kernel_cache as K

REPO = Path(nasp_drake.__file__).resolve().parents[1]


def _write_package(root: Path):
    root.mkdir()
    (root / "__init__.py").write_text("")
    (root / "kernel.py").write_text("from numba import njit\nfrom .constants import LIMIT\n\n\n@njit(cache=True)\n"
                                    "def clip(x):\n    return min(x, LIMIT)\n")
    (root / "constants.py").write_text("LIMIT = 1.0\n")
    (root / "cli.py").write_text("import argparse\n")
    return root


def test_the_key_covers_kernels_and_what_they_import_but_not_the_command_line(tmp_path):
    root = _write_package(tmp_path / "pkg")
    assert [p.name for p in K.kernel_sources([root])] == ["constants.py", "kernel.py"]
    h0 = K.source_hash([root])
    (root / "cli.py").write_text("import argparse  # edited\n")
    assert K.source_hash([root]) == h0
    (root / "constants.py").write_text("LIMIT = 2.0\n")  # a global the kernel freezes at compile time
    h1 = K.source_hash([root])
    assert h1 != h0
    (root / "kernel.py").write_text((root / "kernel.py").read_text().replace("min(", "max("))
    assert K.source_hash([root]) not in (h0, h1)


def test_the_package_key_includes_the_modules_kernels_read_constants_from():
    names = {p.relative_to(REPO).as_posix() for p in K.kernel_sources()}
    assert {"nasp_drake/simulation/fast.py", "nasp_drake/gnc/chain.py", "nasp_drake/gnc/layout.py",
            "nasp_drake/model/vehicle/model.py", "nasp_drake/model/mission.py", "nasp_drake/runtime/jit.py"} <= names
    assert "nasp_drake/simulate.py" not in names and "nasp_drake/optimize.py" not in names


def _import_in_fresh_interpreter(env, code="import nasp_drake, os; print(os.environ['NUMBA_CACHE_DIR'])"):
    env = {k: v for k, v in env.items()}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=REPO, check=True)
    return proc.stdout.strip().splitlines()[-1]


def test_import_points_numba_at_the_folder_of_the_current_sources(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["NASP_DRAKE_CACHE"] = str(tmp_path)
    assert _import_in_fresh_interpreter(env) == str(tmp_path / f"numba-{K.source_hash()}")
    # numba imported first: its configuration is updated all the same
    code = "import numba, nasp_drake; print(numba.config.CACHE_DIR)"
    assert _import_in_fresh_interpreter(env, code) == str(tmp_path / f"numba-{K.source_hash()}")
    # a user's own setting wins
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    assert _import_in_fresh_interpreter(env) == str(tmp_path / "mine")


def test_compiled_kernels_land_in_the_keyed_folder(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["NASP_DRAKE_CACHE"] = str(tmp_path)
    code = ("import numpy as np; from nasp_drake.outcome.termination import termination_code, termination_limits;"
            "x = np.ones(14); x[13] = 1e5; print(termination_code(0.0, x, 10.0, 0.0, termination_limits()))")
    assert _import_in_fresh_interpreter(env, code) == "0"
    folder = tmp_path / f"numba-{K.source_hash()}"
    cached = [p.name for p in folder.rglob("*.nbi")]
    assert any(name.startswith("termination.termination_code") for name in cached), cached


def test_this_process_uses_the_keyed_folder():
    if os.environ.get("NUMBA_CACHE_DIR") == str(K.source_keyed_cache_dir()):
        assert numba.config.CACHE_DIR == str(K.source_keyed_cache_dir())
    else:  # the person running the tests set their own folder
        assert numba.config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"]
