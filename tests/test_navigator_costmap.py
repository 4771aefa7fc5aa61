"""The planning cost map: lethal band from a brute-force clearance, the wall cost's closed form, updates.

References are independent of the code under test: the clearance of each cell is computed here by
brute force over every obstacle cell (and the ring of cells just outside the grid, which counts as
an obstacle), and the cost from the formula of the module docstring evaluated at known distances.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from difnav_cli.navigator.costmap import CostMap, CostMapParams


def brute_clearance(blocked: np.ndarray, res: float) -> np.ndarray:
    """Centre-to-centre distance to the nearest obstacle cell (the grid's border ring included) - res/2."""
    h, w = blocked.shape
    pad = np.ones((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = blocked
    oy, ox = np.nonzero(pad)
    out = np.empty((h, w))
    for iy in range(h):
        for ix in range(w):
            d = np.sqrt((ox - (ix + 1)) ** 2 + (oy - (iy + 1)) ** 2).min()
            out[iy, ix] = 0.0 if blocked[iy, ix] else max(d * res - 0.5 * res, 0.0)
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lethal_band_is_the_brute_force_clearance_below_radius_plus_margin(seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((23, 31)) < 0.04
    res, radius = 0.05, 0.12
    params = CostMapParams(inflation=0.03, wall_distance=0.2)
    cm = CostMap.build(blocked, res, (-1.0, 2.0), radius, params)
    ref = brute_clearance(blocked, res)
    expect_lethal = blocked | (ref < radius + 0.03 - 1e-9)
    assert np.array_equal(cm.lethal, expect_lethal)
    assert np.isinf(cm.cost[expect_lethal]).all() and np.isfinite(cm.cost[~expect_lethal]).all()
    # clearance agrees wherever it is below the cap (beyond it the cost no longer changes)
    below = ref < cm.clearance_cap - 1e-9
    assert np.allclose(cm.clearance[below], ref[below], atol=1e-12)
    assert (cm.clearance[~below] >= cm.clearance_cap - 1e-9).all()


def test_wall_cost_follows_its_closed_form_and_falls_with_clearance():
    # one obstacle column at ix = 0 in a tall grid: cell ix = j (mid-height rows) has clearance
    # j * res - res / 2 to that wall's face; the grid is wide enough that the far border is farther
    res, radius = 0.1, 0.25
    p = CostMapParams(inflation=0.05, wall_weight=8.0, wall_distance=0.6)
    blocked = np.zeros((60, 40), dtype=bool)
    blocked[:, 0] = True
    cm = CostMap.build(blocked, res, (0.0, 0.0), radius, p)
    row = cm.cost[30]
    r_l = radius + 0.05
    for j in range(1, 20):
        d = j * res - 0.5 * res
        if d < r_l - 1e-9:
            assert math.isinf(row[j]), j
        else:
            t = min(max((r_l + 0.6 - d) / 0.6, 0.0), 1.0)
            assert row[j] == pytest.approx(1.0 + 8.0 * t * t, abs=1e-12), j
    finite = row[np.isfinite(row)][:15]
    assert (np.diff(finite) <= 0).all() and finite[0] > 5.0 and finite[-1] == 1.0
    assert cm.min_cost == 1.0


def test_outside_the_grid_is_lethal_and_so_is_the_band_along_the_border():
    res = 0.1
    cm = CostMap.build(np.zeros((30, 30), dtype=bool), res, (0.0, 0.0), 0.2, CostMapParams(inflation=0.0))
    # the border ring sits at -res/2 .. : clearance of column ix is ix * res + res / 2 (centre to the face)
    assert cm.lethal[15, 0] and cm.lethal[15, 1] and not cm.lethal[15, 2]
    assert cm.lethal_at(-0.01, 1.5) and cm.lethal_at(1.5, 3.01) and not cm.lethal_at(1.5, 1.5)
    assert cm.clearance_at(-5.0, 1.0) == 0.0


def test_unknown_cells_cost_more_but_are_not_lethal():
    blocked = np.zeros((40, 40), dtype=bool)
    unknown = np.zeros_like(blocked)
    unknown[:, 20:] = True
    cm = CostMap.build(blocked, 0.1, (0.0, 0.0), 0.2, CostMapParams(unknown_cost=2.5), unknown=unknown)
    assert cm.cost[20, 15] == 1.0 and cm.cost[20, 25] == 3.5
    assert not cm.lethal[20, 25]


@pytest.mark.parametrize("seed", [3, 4])
def test_update_blocked_equals_a_fresh_build(seed):
    rng = np.random.default_rng(seed)
    h, w = 130, 170  # several tiles, so windows overlap and reach the border
    base = rng.random((h, w)) < 0.01
    unknown = rng.random((h, w)) < 0.3
    p = CostMapParams(unknown_cost=0.5)
    cm = CostMap.build(base, 0.05, (0.0, 0.0), 0.25, p, unknown=unknown)
    v0 = cm.version
    new = base.copy()
    new[rng.integers(0, h, 25), rng.integers(0, w, 25)] = True  # learned cells
    gone = np.argwhere(base)[:10]
    new[gone[:, 0], gone[:, 1]] = False  # cells forgotten
    unknown2 = unknown.copy()
    unknown2[5:20, 100:140] = False
    n = cm.update_blocked(new, unknown=unknown2)
    assert n == int(np.count_nonzero(new != base) + np.count_nonzero((unknown2 != unknown) & (new == base)))
    fresh = CostMap.build(new, 0.05, (0.0, 0.0), 0.25, p, unknown=unknown2)
    assert np.array_equal(cm.clearance, fresh.clearance)
    assert np.array_equal(cm.lethal, fresh.lethal)
    assert np.array_equal(cm.cost, fresh.cost)
    lo, hi = cm.cost_range  # what the Dijkstra planner sizes its buckets by
    fin = cm.cost[np.isfinite(cm.cost)]
    assert lo == fin.min() and fin.max() <= hi == 1.0 + p.wall_weight + p.unknown_cost
    assert cm.version == v0 + 1
    assert cm.update_blocked(new) == 0 and cm.version == v0 + 1  # nothing changed: no new version


def test_bad_shapes_are_clear_errors():
    with pytest.raises(ValueError, match="expected shape"):
        CostMap.build(np.zeros((4, 4), dtype=bool), 0.1, (0, 0), 0.2).update_blocked(np.zeros((4, 5), dtype=bool))
    with pytest.raises(ValueError, match="2-D"):
        CostMap.build(np.zeros(4, dtype=bool), 0.1, (0, 0), 0.2)
