"""The tuning objective: failures first, then the Table 3 indexes relative to the start (hand-computed)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from difnav_cli.compare import RunResult
from difnav_cli.tune import objective as obj


def run(world, outcome="goal", **ix):
    base = {"safety_mm": 300.0, "average_velocity_mm_s": 250.0, "smoothness_deg": 1.0, "distance_m": 10.0,
            "time_s": 40.0}
    base.update(ix)
    return RunResult(world, "dif", 0, outcome, base)


def test_figures_mean_over_successes_only():
    figs = obj.figures_by_world([run("a", distance_m=10.0), run("a", distance_m=12.0),
                                 run("a", "collision", distance_m=99.0), run("b", "timeout")])
    assert figs["a"].runs == 3 and figs["a"].success == 2
    assert figs["a"].means["distance_m"] == pytest.approx(11.0)
    assert figs["b"].success == 0 and figs["b"].means["distance_m"] is None
    assert obj.failures(figs) == 2


def test_ratios_are_oriented_so_lower_is_better():
    start = obj.figures_by_world([run("a")])
    # safety 300 -> 400 (better: 300/400), velocity 250 -> 200 (worse: 250/200), smoothness 1 -> 0.5,
    # distance 10 -> 11, time 40 -> 30
    trial = obj.figures_by_world([run("a", safety_mm=400.0, average_velocity_mm_s=200.0, smoothness_deg=0.5,
                                      distance_m=11.0, time_s=30.0)])
    r = obj.ratios(trial, start)
    assert r["safety_mm"] == pytest.approx(0.75)
    assert r["average_velocity_mm_s"] == pytest.approx(1.25)
    assert r["smoothness_deg"] == pytest.approx(0.5)
    assert r["distance_m"] == pytest.approx(1.1)
    assert r["time_s"] == pytest.approx(0.75)
    s = (0.75 + 1.25 + 0.5 + 1.1 + 0.75) / 5
    assert obj.index_score(trial, start) == pytest.approx(s)
    assert obj.value(trial, start) == pytest.approx(s / (1 + s))


def test_start_against_itself_is_one_and_one_half():
    start = obj.figures_by_world([run("a"), run("b", distance_m=5.0)])
    assert obj.index_score(start, start) == pytest.approx(1.0)
    assert obj.value(start, start) == pytest.approx(0.5)


def test_ratio_averages_over_worlds_and_skips_a_world_without_start_figures():
    start = obj.figures_by_world([run("a", distance_m=10.0), run("b", distance_m=10.0), run("c", "timeout")])
    trial = obj.figures_by_world([run("a", distance_m=8.0), run("b", distance_m=12.0), run("c", distance_m=1.0)])
    assert obj.ratios(trial, start)["distance_m"] == pytest.approx((0.8 + 1.2) / 2)


@given(st.integers(0, 5), st.floats(0.01, 50), st.integers(0, 5), st.floats(0.01, 50))
def test_value_orders_lexicographically_on_failures_then_score(f1, s1, f2, s2):
    def figs(failed, score):
        # one world: `failed` failures and one success whose every ratio is `score` against the start
        rs = [run("a", safety_mm=300.0 / score, average_velocity_mm_s=250.0 / score, smoothness_deg=score,
                  distance_m=10.0 * score, time_s=40.0 * score)] + [run("a", "collision")] * failed
        return obj.figures_by_world(rs)

    start = obj.figures_by_world([run("a")])
    v1, v2 = obj.value(figs(f1, s1), start), obj.value(figs(f2, s2), start)
    assert math.floor(v1) == f1
    if f1 != f2:
        assert (v1 < v2) == (f1 < f2)
    elif not math.isclose(s1, s2, rel_tol=1e-9):
        assert (v1 < v2) == (s1 < s2)


def test_no_success_is_worst_of_its_failure_count():
    start = obj.figures_by_world([run("a"), run("a")])
    none = obj.figures_by_world([run("a", "collision"), run("a", "timeout")])
    one = obj.figures_by_world([run("a", "collision"), run("a", distance_m=1e6, time_s=1e6)])
    assert obj.value(one, start) < obj.value(none, start) < 3
    assert obj.failures(none) == 2 and obj.failures(one) == 1


def test_cannot_win_only_when_failures_exceed_the_best():
    assert not obj.cannot_win(2, None)
    assert not obj.cannot_win(2, 2)
    assert obj.cannot_win(3, 2)


def test_pareto_values_failures_then_five_ratios():
    start = obj.figures_by_world([run("a")])
    trial = obj.figures_by_world([run("a", distance_m=20.0), run("a", "collision")])
    v = obj.pareto_values(trial, start)
    assert v[0] == 1.0 and len(v) == 6
    assert v[4] == pytest.approx(2.0)  # distance 20 vs 10


def test_seed_major_order():
    assert obj.seeds_order(["a", "b"], [7, 8]) == [("a", 7), ("b", 7), ("a", 8), ("b", 8)]
