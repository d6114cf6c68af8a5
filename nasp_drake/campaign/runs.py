"""How a run was made, read back: the one reader of a run directory's run.json for every command that consumes a
run (report, refine, ``sensitivity.sweep --from-run``, ``simulate --from-run``).

``python -m nasp_drake.optimize`` records in run.json the whole scenario its ascents flew
(``AscentScenario.to_record``: launch time, target orbit with its RAAN, masses, duration, G&C settings with the
control law, failure rule, insertion rule), whether the decision is lateral, the tables and their fingerprint,
the seed and the decision-vector names. :func:`read_run` turns that back into the same scenario, so a consumer
flies an individual exactly as the optimiser did. A run.json written before the scenario was recorded is
reconstructed from its other fields (masses, target RAAN, control law, failure rule, duration; the insertion of
those versions was the thesis's along-velocity burn), and says so in ``RunRecord.source``.
"""

from __future__ import annotations

import json
import math
import shlex
from pathlib import Path
from typing import NamedTuple

from ..gnc.decision import Decision
from ..gnc.settings import GncSettings
from ..outcome.objectives import TargetOrbit
from ..simulation.scenario import AscentScenario


class RunRecordError(ValueError):
    """A run directory whose record cannot be read or honoured (one line for the user)."""


class RunRecord(NamedTuple):
    run_dir: Path
    scenario: AscentScenario  # every setting the run's ascents flew with
    lateral: bool  # decision vectors with the lateral parameters (Table 8.9 + 8.12)
    tables: str  # folder of the vehicle tables the run read
    tables_fingerprint: str | None  # runtime.records.tables_fingerprint of those tables (None in old records)
    decision_names: tuple  # the decision vector's layout in the run's CSVs
    seed: int | None
    launch_time_s: float
    source: str  # "recorded" or how an older record was reconstructed
    meta: dict  # the whole run.json


def _reconstructed(meta: dict) -> AscentScenario:
    config = meta.get("config", {})
    kwargs = {"launch_time_s": float(meta.get("launch_time_s", 0.0)), "insertion": "thesis",
              "failure_rule": meta.get("failure_rule", config.get("failure_rule", "strict")),
              "settings": GncSettings(control_law=meta.get("control_law", config.get("control_law", "robust")))}
    if "duration_s" in config:
        kwargs["duration_s"] = float(config["duration_s"])
    masses = meta.get("masses") or {}
    if "take_off_mass_kg" in masses:
        kwargs["take_off_mass_kg"] = float(masses["take_off_mass_kg"])
        kwargs["empty_mass_kg"] = float(masses["empty_mass_kg"])
    raan = (meta.get("target_orbit") or {}).get("raan_rad")
    if raan is not None:
        kwargs["target"] = TargetOrbit()._replace(raan=float(raan))
    return AscentScenario(**kwargs)


def read_run(run_dir) -> RunRecord:
    """The record of the run in ``run_dir`` (a ``t0_<t0>s/seed_<seed>`` folder written by optimize)."""
    run_dir = Path(run_dir)
    path = run_dir / "run.json"
    if not path.is_file():
        raise RunRecordError(f"{run_dir} is not a run directory (no run.json; expected t0_<t0>s/seed_<seed>/ "
                             "from python -m nasp_drake.optimize)")
    try:
        meta = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RunRecordError(f"{path}: unreadable ({exc})") from None
    config = meta.get("config", {})
    try:
        if "scenario" in meta:
            scenario, source = AscentScenario.from_record(meta["scenario"]), "recorded"
        else:
            scenario = _reconstructed(meta)
            source = ("reconstructed from an older run.json (masses, target RAAN, control law, failure rule, "
                      "duration; thesis insertion)")
    except (TypeError, ValueError) as exc:
        raise RunRecordError(f"{path}: its scenario cannot be flown by this version: {exc}") from None
    names = tuple(meta.get("decision_names") or ())
    lateral = bool(meta.get("lateral", config.get("lateral", False)))
    fingerprint = (meta.get("code_fingerprint") or {}).get("tables")
    return RunRecord(run_dir, scenario, lateral, str(meta.get("tables", config.get("tables", ""))), fingerprint,
                     names, meta.get("seed"), float(meta.get("launch_time_s", scenario.launch_time_s)), source, meta)


def run_tables(record: RunRecord, override=None) -> str:
    """The tables to fly ``record``'s individuals with: ``override``, else the run's own folder, else the default
    tables when their fingerprint is the run's (a committed run moved to another machine); otherwise refused."""
    from ..model.vehicle.tables import default_table_dir
    from ..runtime.records import tables_fingerprint

    if override is not None:
        if not Path(override).is_dir():
            raise RunRecordError(f"--tables {override}: no such folder (it holds the vehicle tables)")
        return str(override)
    candidates = [Path(record.tables)] if record.tables else []
    candidates.append(Path(default_table_dir()))
    for folder in candidates:
        if folder.is_dir() and (record.tables_fingerprint is None
                                or tables_fingerprint(folder) == record.tables_fingerprint):
            return str(folder)
    raise RunRecordError(f"{record.run_dir}: the run read tables {record.tables} (fingerprint "
                         f"{record.tables_fingerprint}); neither that folder nor the default tables match it: give "
                         "the run's tables with --tables")


def decision_of(record: RunRecord, row) -> Decision:
    """The Decision of a CSV row (or mapping) of ``record``'s run."""
    from ..gnc.decision import LATERAL_NAMES, LONGITUDINAL_NAMES
    names = record.decision_names or (LATERAL_NAMES if record.lateral else LONGITUDINAL_NAMES)
    return Decision.from_vector([float(row[n]) for n in names], lateral=record.lateral)


def write_decision(path, decision: Decision):
    """The decision vector as the JSON file ``simulate --decision-vector`` reads (every float exact)."""
    Path(path).write_text(json.dumps(decision.to_dict(), indent=1) + "\n")


def simulate_command(run_dir, decision_file, out="runs/reflown", path="fast") -> str:
    """The one ``simulate`` command that flies ``decision_file`` again with the run's own settings."""
    return " ".join(["python -m nasp_drake.simulate --from-run", shlex.quote(str(run_dir)), "--decision-vector",
                     shlex.quote(str(decision_file)), "--path", path, "--out", shlex.quote(str(out))])


def scenario_summary(scenario: AscentScenario) -> str:
    """One line of the settings a user checks first."""
    return (f"t0 = {scenario.launch_time_s:g} s, masses {scenario.take_off_mass_kg:,.0f} / {scenario.empty_mass_kg:,.0f}"
            f" kg, {scenario.settings.control_law} G&C, {scenario.failure_rule} failure rule, {scenario.insertion} "
            f"insertion, target RAAN {math.degrees(scenario.target.raan):.4f} deg, duration {scenario.duration_s:g} s")


__all__ = ["RunRecord", "RunRecordError", "decision_of", "read_run", "run_tables", "scenario_summary",
           "simulate_command", "write_decision"]
