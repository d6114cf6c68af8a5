"""The cold-start measurement of ``benchmarks --json`` (issue 27): its child program and its table row."""

from nasp_drake import benchmarks
from nasp_drake.measure import benchmarks as measure


def test_the_child_program_compiles_and_imports_both_layouts():
    code = compile(measure._FIRST_ASCENT_CHILD, "<first-ascent child>", "exec")
    assert code is not None
    # the layered package and the layout of commit 326b0f8 (the baseline it is compared with)
    assert "nasp_drake.simulation.scenario" in measure._FIRST_ASCENT_CHILD
    assert "nasp_drake.vehicle.data" in measure._FIRST_ASCENT_CHILD


def test_the_table_reports_a_skipped_cold_start():
    row = {"steps": 1, "fast_s_per_ascent": 0.1, "fast_us_per_step": 1.0, "fast_cpu_s_per_ascent": 0.1,
           "plant_floor_s_per_ascent": 0.05, "fast_over_plant_floor": 2.0, "bare_lookup_s_per_ascent": 0.02,
           "fast_over_floor": 5.0, "drake_s_per_ascent": None, "batch_size": 2, "batch_ascents_per_s": 10.0,
           "batch_one_thread_ascents_per_s": 5.0, "batch_speedup_all_cores_vs_one": 2.0, "batch_cores_used": 2.0,
           "batch_cpu_overhead": 1.0, "campaign_450k_hours_projected": 12.5, "cores": 2, "load_average": [0.5, 0.5],
           "cold_start_s": None}
    assert [r for r in benchmarks._table(row).splitlines() if r.startswith("first ascent, fresh kernel cache")][0].endswith("skipped")
    text = benchmarks._table({**row, "cold_start_s": 60.0, "warm_start_s": 2.0})
    assert "60.0 s / 2.0 s" in text
