"""python -m nasp_drake.drake_profile: the per-step breakdown of the Drake path adds up and counts real work."""

import json

import pytest

from nasp_drake import drake_profile


def test_breakdown_of_a_short_ascent_adds_up(capsys):
    assert drake_profile.main(["--duration", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["steps"] == 30  # 3 s at the 0.1 s step
    parts = out["update_us"] + out["four_derivatives_us"] + out["probe_us"] + out["rk4_arithmetic_termination_loop_us"]
    assert parts == pytest.approx(out["us_per_step"], rel=1e-9)
    assert min(out["update_us"], out["four_derivatives_us"], out["probe_us"]) > 0.0
    # every step evaluates ports, calls the LeafSystems and their compiled kernels
    assert out["evaluations_per_step"] >= 1 and out["python_callbacks_per_step"] >= 4 and out["kernel_calls_per_step"] >= 5


def test_a_non_positive_duration_is_refused(capsys):
    with pytest.raises(SystemExit) as exit_info:
        drake_profile.main(["--duration", "0"])
    assert exit_info.value.code == 2 and "--duration must be a positive" in capsys.readouterr().err
