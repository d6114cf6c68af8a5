"""Diagram export: every system and its named connections appear in the graph."""

import shutil

import pytest

from nasp_drake.diagram import export, main
from synthetic import write_synthetic_table_dir


def test_export_writes_the_ascent_graph(tmp_path):
    tables = tmp_path / "tables"
    tables.mkdir()
    write_synthetic_table_dir(tables)
    written = export(tmp_path / "out", tables)
    dot = (tmp_path / "out" / "nasp_ascent.dot").read_text()
    for name in ("vehicle_plant", "environment", "actuator_hold", "phase_manager", "throttle_guidance",
                 "trim_control", "attitude_guidance", "attitude_control"):
        assert name in dot
    for port in ("actuators", "flight_condition", "commands_out", "environment"):
        assert port in dot
    if shutil.which("dot"):
        assert (tmp_path / "out" / "nasp_ascent.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
    out = tmp_path / "out"
    expected = [out / f"{name}.{ext}" for name in ("nasp_ascent", "nasp_open_loop")
                for ext in (("dot", "svg") if shutil.which("dot") else ("dot",))]
    assert written == expected and all(p.stat().st_size > 0 for p in written)


def _error_line(capsys, *args):
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1, err
    return err[0]


def test_cli_rejects_a_missing_tables_folder_and_an_out_that_is_a_file(tmp_path, capsys):
    line = _error_line(capsys, "--out", tmp_path / "o", "--tables", tmp_path / "none")
    assert "vehicle table folder" in line and "does not exist" in line and "NASP_DRAKE_TABLES" in line
    taken = tmp_path / "taken"
    taken.write_text("x")
    assert "exists and is not a folder" in _error_line(capsys, "--out", taken)
    assert "cannot create the folder" in _error_line(capsys, "--out", taken / "sub")
