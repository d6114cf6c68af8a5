"""The side-by-side cold-start measurement: its schedule and its refusals (the measurement itself takes minutes and
two cores: docs/speed.md has its numbers)."""

import pytest

from nasp_drake.measure import cold_start_pair as P


def test_the_trees_swap_cores_every_round_so_each_gets_each_core_equally():
    s = P.schedule(4)
    assert s == [("this", "other"), ("other", "this"), ("this", "other"), ("other", "this")]
    for r in (2, 6, 20):
        core0 = [order[0] for order in P.schedule(r)]
        assert core0.count("this") == core0.count("other") == r // 2


@pytest.mark.parametrize("argv,needle", [
    (["--against", ".", "--rounds", "1"], "--rounds must lie in [2, 20], got 1"),
    (["--against", ".", "--rounds", "21"], "--rounds must lie in [2, 20], got 21"),
    (["--against", "/nonexistent/tree"], "not a source tree of this package"),
])
def test_bad_arguments_are_refused_with_the_accepted_range(capsys, argv, needle):
    with pytest.raises(SystemExit) as exc:
        P.main(argv)
    assert exc.value.code == 2
    assert needle in capsys.readouterr().err
