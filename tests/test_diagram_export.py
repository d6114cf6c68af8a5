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
    for port in ("actuators", "flight_condition", "commands_out", "environment", "signals_in", "held_actuators",
                 "delta_v_budget_rates", "delta_v_budget"):
        assert port in dot
    if shutil.which("dot"):
        assert (tmp_path / "out" / "nasp_ascent.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
    out = tmp_path / "out"
    expected = [out / f"{name}.{ext}" for name in ("nasp_ascent", "nasp_open_loop")
                for ext in (("dot", "svg") if shutil.which("dot") else ("dot",))]
    assert written == expected and all(p.stat().st_size > 0 for p in written)


def _source_of(diagram, system, input_name):
    """(system name, output port name) feeding ``system``'s input ``input_name`` in ``diagram``."""
    port = system.GetInputPort(input_name)
    source, output_index = diagram.connection_map()[(system, port.get_index())]
    return source.get_name(), source.get_output_port(output_index).get_name()


def test_the_stages_pass_typed_signals_in_the_order_of_fig_7_5(tmp_path):
    from nasp_drake.gnc.decision import nominal_decision
    from nasp_drake.simulation.builders import build_ascent_diagram
    from nasp_drake.simulation.runner import load_tables
    from nasp_drake.systems.gnc import GncSignals

    tables = tmp_path / "tables"
    tables.mkdir()
    write_synthetic_table_dir(tables)
    vehicle = load_tables(tables)
    d = build_ascent_diagram(vehicle, vehicle.params(0.0), nominal_decision().gnc())
    names = [s.get_name() for s in d.stages]
    assert names == ["throttle_guidance", "trim_control", "attitude_guidance", "attitude_control"]
    assert _source_of(d.diagram, d.stages[0], "held_actuators") == ("actuator_hold", d.hold.get_output_port().get_name())
    for before, stage in zip(d.stages, d.stages[1:]):
        assert _source_of(d.diagram, stage, "signals_in") == (before.get_name(), "signals")
        assert isinstance(stage.GetInputPort("signals_in").Allocate().get_value(), GncSignals)
    assert _source_of(d.diagram, d.hold, d.hold.get_input_port().get_name()) == ("attitude_control", "actuators_out")
    assert _source_of(d.diagram, d.budget, d.budget.get_input_port().get_name()) == ("vehicle_plant",
                                                                                     "delta_v_budget_rates")


def test_gnc_signals_name_every_slot_of_the_layouts():
    import numpy as np

    from nasp_drake.gnc import layout as C
    from nasp_drake.systems.gnc import GncSignals
    from nasp_drake.model.vehicle import model as M

    u, c = np.arange(M.U_SIZE, dtype=float), 100.0 + np.arange(C.C_SIZE)
    s = GncSignals(u, c)
    assert s.equivalence_ratio == M.U_EQUIVALENCE_RATIO and s.rcs_z == M.U_RCS_Z
    assert s.alpha_cmd == 100.0 + C.C_ALPHA_CMD and s.elevon_trim == 100.0 + C.C_ELEVON_TRIM
    assert len(GncSignals.ACTUATOR_SLOTS) == M.U_SIZE and len(GncSignals.COMMAND_SLOTS) == C.C_SIZE
    assert sorted(GncSignals.COMMAND_SLOTS.values()) == list(range(C.C_SIZE))
    with pytest.raises(AttributeError, match="no slot 'alpha'.*alpha_cmd"):
        s.alpha
    with pytest.raises(ValueError, match="takes 9 actuators"):
        GncSignals(np.zeros(3))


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


def test_the_exported_graph_has_the_same_bytes_on_every_run():
    from nasp_drake.diagram import stable_graphviz

    first = "digraph _10 {\nsubgraph cluster10diagram {\ns1 [label=a]\ns9 [label=b]\ns1:y0:e -> s9:u0:w\ns9:y0:e -> s1:u0:w\n}"
    later = "digraph _22 {\nsubgraph cluster22diagram {\ns13 [label=a]\ns21 [label=b]\ns21:y0:e -> s13:u0:w\ns13:y0:e -> s21:u0:w\n}"
    assert stable_graphviz(first) == stable_graphviz(later)
    assert "digraph _0 {" in stable_graphviz(first) and "cluster0diagram" in stable_graphviz(first)
