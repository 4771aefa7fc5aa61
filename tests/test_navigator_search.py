"""The compiled grid search (difnav_cli/navigator/_search.c) against the Python reference: the same bits.

The Python search is itself held to a brute-force Bellman-Ford in test_navigator_planners.py; here
the C loops must reproduce it exactly (same paths, same costs, same cost-to-go fields) on random
cost grids of many shapes, and refuse bad buffers with an error instead of reading past them.
"""

from __future__ import annotations

import shlex
import shutil
import sysconfig

import numpy as np
import pytest

from difnav_cli.navigator import search


def _compiler_available() -> bool:
    cc = sysconfig.get_config_var("CC") or "cc"
    return shutil.which(shlex.split(cc)[0]) is not None


def test_extension_is_built_where_a_compiler_exists():
    # setup.py marks the extension optional so an install without a compiler still works; on a machine
    # with one, a failed build would silently cost the planner its speed: fail here instead
    if not _compiler_available():
        pytest.skip("no C compiler: the Python search is the one in use")
    assert search.compiled_available(), "difnav_cli/navigator/_search.c was not built: run `pip install -e .` again"


needs_ext = pytest.mark.skipif(not search.compiled_available(), reason="C extension not built (no compiler)")


def random_costs(rng, h, w, p_lethal):
    """Costs in [1, 9) with a fraction of lethal cells, and many exact ties (a few distinct values)
    so the (key, index) ordering of the open set is exercised."""
    c = 1.0 + rng.integers(0, 4, (h, w)) * rng.choice([0.5, 2.0, 2.25])
    c[rng.random((h, w)) < p_lethal] = np.inf
    return c


CASES = [(1, 1), (1, 17), (13, 1), (2, 2), (9, 11), (40, 31), (64, 64)]


@needs_ext
@pytest.mark.parametrize("h,w", CASES)
@pytest.mark.parametrize("seed", range(4))
def test_astar_compiled_equals_python(h, w, seed):
    rng = np.random.default_rng(seed * 100 + h * w)
    cost = random_costs(rng, h, w, [0.0, 0.2, 0.4, 0.6][seed])
    res = float(rng.choice([0.05, 0.1, 0.25]))
    free = np.argwhere(np.isfinite(cost))
    if len(free) == 0:
        pytest.skip("no free cell")
    for _ in range(10):
        sy, sx = free[rng.integers(len(free))]
        gy, gx = free[rng.integers(len(free))]
        c_min = float(cost[np.isfinite(cost)].min())
        a = search.astar(cost, res, (sx, sy), (gx, gy), c_min, compiled=True)
        b = search.astar(cost, res, (sx, sy), (gx, gy), c_min, compiled=False)
        assert a == b, (sx, sy, gx, gy)  # None == None, or the same cell list and the same float cost


@needs_ext
@pytest.mark.parametrize("h,w", CASES)
@pytest.mark.parametrize("seed", range(3))
def test_dijkstra_compiled_equals_python(h, w, seed):
    rng = np.random.default_rng(seed * 7 + h + w)
    cost = random_costs(rng, h, w, [0.0, 0.25, 0.5][seed])
    free = np.argwhere(np.isfinite(cost))
    if len(free) == 0:
        pytest.skip("no free cell")
    gy, gx = free[rng.integers(len(free))]
    d1, n1 = search.dijkstra(cost, 0.1, (gx, gy), compiled=True)
    d2, n2 = search.dijkstra(cost, 0.1, (gx, gy), compiled=False)
    assert d1.tobytes() == d2.tobytes()
    assert np.array_equal(n1, n2)
    assert d1[gy, gx] == 0.0 and n1[gy, gx] == -1


@needs_ext
def test_a_lethal_source_reaches_nothing_on_both_paths():
    cost = np.ones((5, 5))
    cost[2, 2] = np.inf
    for compiled in (True, False):
        d, n = search.dijkstra(cost, 0.1, (2, 2), compiled=compiled)
        assert d[2, 2] == 0.0 and np.isinf(np.delete(d.ravel(), 12)).all() and (n == -1).all()
        assert search.astar(cost, 0.1, (2, 2), (0, 0), 1.0, compiled=compiled) is None


@needs_ext
def test_compiled_search_rejects_bad_buffers_and_cells():
    c = search._c
    cost = np.ones(12)
    with pytest.raises(ValueError, match="outside the grid"):
        c.astar(cost, 4, 3, 0, 12, 0.05, 0.07, 0.1, 0.4)
    with pytest.raises(ValueError, match="outside the grid"):
        c.astar(cost, 4, 3, -1, 5, 0.05, 0.07, 0.1, 0.4)
    with pytest.raises(ValueError, match="cost"):
        c.astar(np.ones(11), 4, 3, 0, 5, 0.05, 0.07, 0.1, 0.4)  # too short for the grid
    with pytest.raises(ValueError, match="cost"):
        c.astar(np.ones(12, dtype=np.float32), 4, 3, 0, 5, 0.05, 0.07, 0.1, 0.4)
    with pytest.raises(ValueError, match="positive"):
        c.astar(cost, 0, 3, 0, 0, 0.05, 0.07, 0.1, 0.4)
    dist, nxt = np.empty(12), np.empty(12, dtype=np.int64)
    with pytest.raises(ValueError, match="nxt"):
        c.dijkstra(cost, 4, 3, 0, 0.05, 0.07, 0.05, 32, dist, np.empty(12, dtype=np.int32))
    with pytest.raises(ValueError, match="dist"):
        c.dijkstra(cost, 4, 3, 0, 0.05, 0.07, 0.05, 32, np.empty(13), nxt)
    ro = np.empty(12)
    ro.flags.writeable = False
    with pytest.raises((ValueError, BufferError, TypeError)):
        c.dijkstra(cost, 4, 3, 0, 0.05, 0.07, 0.05, 32, ro, nxt)
    with pytest.raises(ValueError, match="buckets"):
        c.dijkstra(cost, 4, 3, 0, 0.05, 0.07, 0.0, 30, dist, nxt)
    with pytest.raises(RuntimeError, match="not built"):
        if search._c is not None:
            saved, search._c = search._c, None
            try:
                search.astar(np.ones((2, 2)), 0.1, (0, 0), (1, 1), 1.0, compiled=True)
            finally:
                search._c = saved


@pytest.mark.parametrize("seed", range(5))
def test_bucket_queue_gives_the_heaps_costs_bit_for_bit(seed):
    # Dial's buckets (search.bucket_plan) against the plain binary-heap Dijkstra, both in Python: the
    # same cost-to-go to the last bit (each is the minimum over the same predecessors); only the
    # choice between two exactly equal routes may differ, so nxt must at least be a least-cost step
    rng = np.random.default_rng(50 + seed)
    cost = random_costs(rng, 37, 29, 0.3)
    free = np.argwhere(np.isfinite(cost))
    gy, gx = free[rng.integers(len(free))]
    h, w = cost.shape
    hs, hd = search._steps(0.1)
    delta, nb = search.bucket_plan(cost, hs, hd)
    assert nb > 0
    flat = cost.ravel().tolist()
    d_heap, _ = search._dijkstra_py(flat, w, h, gy * w + gx, hs, hd)
    d_bkt, n_bkt = search._dijkstra_buckets_py(flat, w, h, gy * w + gx, hs, hd, delta, nb)
    assert np.array(d_heap).tobytes() == np.array(d_bkt).tobytes()
    for i, n in enumerate(n_bkt):
        if n >= 0:
            diag = (i % w != n % w) and (i // w != n // w)
            step = (flat[i] + flat[n]) * (hd if diag else hs)
            assert d_bkt[i] == d_bkt[n] + step


@needs_ext
def test_a_cost_range_too_wide_for_buckets_uses_the_heap_on_both_paths():
    rng = np.random.default_rng(9)
    cost = random_costs(rng, 30, 30, 0.2)
    cost[5, 5] = 1e7  # max / min cost ratio beyond MAX_BUCKETS buckets
    assert search.bucket_plan(cost, 0.05, 0.07) == (0.0, 0)
    gy, gx = np.argwhere(np.isfinite(cost))[0]
    d1, n1 = search.dijkstra(cost, 0.1, (gx, gy), compiled=True)
    d2, n2 = search.dijkstra(cost, 0.1, (gx, gy), compiled=False)
    assert np.isfinite(d1).sum() > 100
    assert d1.tobytes() == d2.tobytes() and np.array_equal(n1, n2)
