"""The Supervisor on the paper's rule base: hand-computed covariances from Tables 1 and 2 and DESIGN §4's
sets, invariants (bounds, partition of unity, batch == scalar), and explain().

Sets (m): TS (0, 0, 0.3, 0.6), S (0.3, 0.6, 1.0), M (0.6, 1.0, 1.5), B (1.0, 1.5, 2.2), TB (1.5, 2.2, inf);
side_product uses the breakpoints squared. Singletons TS 0.01, S 0.1, M 1, B 10, TB 100.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from difnav_cli.config.rulebase import load_rulebase
from difnav_cli.fuzzy import Supervisor

ROOT = Path(__file__).resolve().parents[1]
RB = load_rulebase(ROOT / "rules" / "paper.yaml")
SUP = Supervisor(RB.fuzzy)
TS, S, M, B, TB = 0.01, 0.1, 1.0, 10.0, 100.0
REL = 1e-12


def R(d_min, d_l, d_r, sup=SUP):
    return dict(zip(sup.names, sup.covariances(d_min, d_l * d_r, min(d_l, d_r))))


def test_names_are_canonical_and_in_table_order():
    assert SUP.names == ("corridor", "point_to_point", "obstacle_avoidance", "wall_following")


@pytest.mark.parametrize("d_l, d_r", [(0.3, 0.3), (0.9, 0.9), (2.0, 5.0), (5.0, 5.0)])
def test_obstacle_close_ahead(d_l, d_r):
    # d_min = 0.1 is TS only (membership 1): row TS of Table 2 is TB/TS/TB everywhere, of Table 1 TB
    r = R(0.1, d_l, d_r)
    assert r["obstacle_avoidance"] == pytest.approx(TS, rel=REL)
    assert r["point_to_point"] == pytest.approx(TB, rel=REL)
    assert r["wall_following"] == pytest.approx(TB, rel=REL)
    assert r["corridor"] == pytest.approx(TB, rel=REL)


def test_middle_of_a_1_8_m_corridor_with_nothing_ahead():
    # d_min = 5 (TB), d_l = d_r = 0.9: side_product 0.81 is S (0.296875) and M (0.703125), both TS in
    # Table 1's TB row, so R1 = TS. side_min 0.9 is S (0.25) and M (0.75): Table 2 TB row gives
    # R2 = 0.25 TB + 0.75 B = 32.5, R3 = TB, R4 = TS.
    r = R(5.0, 0.9, 0.9)
    assert r["corridor"] == pytest.approx(TS, rel=REL)
    assert r["point_to_point"] == pytest.approx(0.25 * TB + 0.75 * B, rel=REL)
    assert r["obstacle_avoidance"] == pytest.approx(TB, rel=REL)
    assert r["wall_following"] == pytest.approx(TS, rel=REL)


def test_open_space_trusts_point_to_point():
    r = R(5.0, 5.0, 5.0)
    assert r == pytest.approx({"corridor": TB, "point_to_point": TS, "obstacle_avoidance": TB, "wall_following": TB})


def test_something_one_metre_ahead_in_open_space_distrusts_all():
    # d_min = 1.0 is M only; sides 5 m are TB: Table 1 (M, TB) = TB, Table 2 (M, TB) = TB/TB/TB
    assert R(1.0, 5.0, 5.0) == pytest.approx({n: TB for n in SUP.names})


def test_mixed_case_by_hand():
    # d_min 0.8: S 0.5, M 0.5; side_min 1.2: M 0.6, B 0.4 -> betas (S,M) .3, (S,B) .2, (M,M) .3, (M,B) .2
    # Table 2 cells: (S,M) TB/TS/B, (S,B) TB/TS/TB, (M,M) TB/TB/TS, (M,B) TB/TB/TB
    r = dict(zip(SUP.names, SUP.covariances(0.8, 5.0 * 5.0, 1.2)))
    assert r["point_to_point"] == pytest.approx(TB, rel=REL)
    assert r["obstacle_avoidance"] == pytest.approx(0.3 * TS + 0.2 * TS + 0.3 * TB + 0.2 * TB, rel=REL)
    assert r["wall_following"] == pytest.approx(0.3 * B + 0.2 * TB + 0.3 * TS + 0.2 * TB, rel=REL)


def test_min_conjunction_by_hand():
    sup = Supervisor(dataclasses.replace(RB.fuzzy, conjunction="min"))
    # betas min(.5,.6) = .5, min(.5,.4) = .4, .5, .4; sum 1.8
    r = dict(zip(sup.names, sup.covariances(0.8, 25.0, 1.2)))
    assert r["wall_following"] == pytest.approx((0.5 * B + 0.4 * TB + 0.5 * TS + 0.4 * TB) / 1.8, rel=REL)
    x = np.array([0.8]), np.array([25.0]), np.array([1.2])
    assert sup.covariances_batch(*x)[0] == pytest.approx(sup.covariances(0.8, 25.0, 1.2), rel=REL)


def test_explain_lists_fired_rules_with_strengths():
    fired = SUP.explain(5.0, 0.81, 0.9)
    assert [(f["table"], f["row"], f["column"]) for f in fired] == [
        ("table_1", "TB", "S"), ("table_1", "TB", "M"), ("table_2", "TB", "S"), ("table_2", "TB", "M")]
    assert [f["strength"] for f in fired] == pytest.approx([0.19 / 0.64, 0.45 / 0.64, 0.25, 0.75])


def test_nothing_fires_means_distrust():
    # NaN belongs to no set: the largest singleton, never a division by zero
    assert SUP.covariances(float("nan"), 1.0, 1.0) == (TB,) * 4
    assert np.all(SUP.covariances_batch([float("nan")], [1.0], [1.0]) == TB)


def brute_force_covariances(x):
    """Every rule of every table, fired or not, as the paper's fuzzy mean sum(beta b) / sum(beta)."""
    from difnav_cli.fuzzy.engine import fuzzy_mean

    def mu(inp, set_name):
        fs = RB.fuzzy.input(inp)
        return fs.sets[fs.set_names.index(set_name)].build().mu(x[("d_min", "side_product", "side_min").index(inp)])

    values = RB.fuzzy.singleton_values
    out = {}
    for t in RB.fuzzy.tables:
        betas, cells = [], []
        for i, r in enumerate(t.row_sets):
            for j, c in enumerate(t.column_sets):
                betas.append(mu(t.rows, r) * mu(t.columns, c))  # product conjunction (paper.yaml)
                cells.append(t.cells[i][j])
        for k, name in enumerate(t.outputs):
            out[name] = fuzzy_mean(betas, [values[cell[k]] for cell in cells])
    return tuple(out[n] for n in SUP.names)


def test_scalar_path_equals_a_brute_force_fuzzy_mean():
    rng = np.random.default_rng(1)
    pts = [0.0, 0.3, 0.6, 1.0, 1.5, 2.2, 5.0]  # the breakpoints themselves, where a branch could slip
    situations = [(d, s * s, s) for d in pts for s in pts]
    situations += [(d_min, d_l * d_r, min(d_l, d_r)) for d_min, d_l, d_r in rng.uniform(0.0, 5.0, size=(300, 3))]
    for x in situations:
        assert SUP.covariances(*x) == pytest.approx(brute_force_covariances(x), rel=REL)


distance = st.floats(min_value=0.0, max_value=5.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(distance, distance, distance)
def test_R_between_smallest_and_largest_singleton(d_min, d_l, d_r):
    for v in SUP.covariances(d_min, d_l * d_r, min(d_l, d_r)):
        assert TS * (1 - 1e-12) <= v <= TB * (1 + 1e-12)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=0.0, max_value=25.0, allow_nan=False))
def test_paper_sets_are_a_partition_of_unity(x):
    for inp in RB.fuzzy.inputs:
        if x <= inp.universe[1]:
            assert sum(s.build().mu(x) for s in inp.sets) == pytest.approx(1.0, rel=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(distance, distance, distance), min_size=1, max_size=50))
def test_batch_equals_scalar(situations):
    a = np.array(situations)
    d_min, sp, sm = a[:, 0], a[:, 1] * a[:, 2], np.minimum(a[:, 1], a[:, 2])
    batch = SUP.covariances_batch(d_min, sp, sm)
    assert batch.shape == (len(situations), 4)
    for i in range(len(situations)):
        assert batch[i] == pytest.approx(SUP.covariances(d_min[i], sp[i], sm[i]), rel=1e-12)
