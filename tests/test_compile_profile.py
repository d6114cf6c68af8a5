"""The compile profile's bookkeeping: nested compile events give exclusive and inclusive times per dispatcher."""

from nasp_drake.measure.compile_profile import CompileTimes


def test_nested_compilations_are_subtracted_from_the_caller():
    # a opens at 0; b (one signature) 1-4 inside it; b (another) 5-10 inside a, with c 6-7.5 inside that b
    ticks = iter([0.0, 1.0, 4.0, 5.0, 6.0, 7.5, 10.0])
    clock = lambda: next(ticks)
    t = CompileTimes(clock)
    t.start("a")        # 0
    t.start("b")        # 1
    t.end()             # 4: b 3 s
    t.start("b")        # 5 (another signature)
    t.start("c")        # 6
    t.end()             # 7.5: c 1.5 s, nested in b
    t.end()             # 10: this b 5 s inclusive, 3.5 s exclusive
    assert t.stack == [["a", 0.0, 8.0]]
    assert t.count == {"b": 2, "c": 1}
    assert t.inclusive["b"] == 8.0 and t.exclusive["b"] == 6.5
    assert t.exclusive["c"] == 1.5
    rows = t.rows()
    assert [r["dispatcher"] for r in rows] == ["b", "c"]
