"""The compiled ring read (difnav_cli/sim/_ring.c) against the numpy path: the same bits, and no bad index.

The numpy path is itself held to closed forms in test_sim_sonar.py; here the C loop must reproduce it
exactly (same float operations in the same order), from random poses with noise, near and beyond
the grid's edge, for other cone samplings, and over a whole simulated episode.
"""

from __future__ import annotations

import shlex
import shutil
import sysconfig
from pathlib import Path

import numpy as np
import pytest

from difnav_cli.config.rulebase import load_rulebase
from difnav_cli.geometry import Pose
from difnav_cli.sim import sonar_model
from difnav_cli.sim.runner import Simulation
from difnav_cli.sim.sonar_model import SonarModel, SonarNoise
from difnav_cli.sim.world import load_world

ROOT = Path(__file__).resolve().parents[1]


def _compiler_available() -> bool:
    cc = sysconfig.get_config_var("CC") or "cc"
    return shutil.which(shlex.split(cc)[0]) is not None


def test_extension_is_built_where_a_compiler_exists():
    # setup.py marks the extension optional so an install without a compiler still works; on a
    # machine with one, a failed build would silently cost the simulator its speed: fail here instead.
    if not _compiler_available():
        pytest.skip("no C compiler: the numpy path is the one in use")
    assert sonar_model._Ring is not None, "difnav_cli/sim/_ring.c was not built: run `pip install -e .` again"


needs_ext = pytest.mark.skipif(sonar_model._Ring is None, reason="C extension not built (no compiler)")


@pytest.fixture(scope="module")
def office():
    return load_world(ROOT / "worlds" / "office.yaml")


def _pair(world, **kw):
    noise = kw.pop("noise", world.sonar)
    fast = SonarModel(world.grid, noise, np.random.default_rng(7), **kw)
    slow = SonarModel(world.grid, noise, np.random.default_rng(7), compiled=False, **kw)
    assert fast.compiled and not slow.compiled
    return fast, slow


def _poses(world, n, margin, seed=3):
    rng = np.random.default_rng(seed)
    x0, x1, y0, y1 = world.grid.extent
    xs = rng.uniform(x0 - margin, x1 + margin, n)
    ys = rng.uniform(y0 - margin, y1 + margin, n)
    th = rng.uniform(-4.0, 4.0, n)  # beyond +-pi too: the heading bin wraps
    return [Pose(float(x), float(y), float(t)) for x, y, t in zip(xs, ys, th)]


@needs_ext
@pytest.mark.parametrize("ideal", [False, True])
def test_compiled_equals_numpy_bit_for_bit(office, ideal):
    fast, slow = _pair(office, ideal=ideal)
    # margin 0: inside the grid, most poses in walls or free space alike (the table covers both)
    for p in _poses(office, 3000, 0.0):
        a, b = fast.read(p), slow.read(p)
        assert a.tobytes() == b.tobytes(), p


@needs_ext
def test_compiled_equals_numpy_at_and_beyond_the_grid_edge(office):
    # within ~0.3 m of the edge some transducers are off the grid (they see nothing); far off, all are
    fast, slow = _pair(office)
    x0, x1, y0, y1 = office.grid.extent
    edge = [Pose(x0 + d, 0.5 * (y0 + y1), t) for d in (-0.4, -0.01, 0.0, 0.05, 0.2, 0.35) for t in (0.0, 3.1, -1.6)]
    edge += [Pose(x1 - 0.1, y1 - 0.1, 0.7), Pose(x0 - 50.0, y0 - 50.0, 0.0), Pose(x1 + 1e6, 0.0, 2.0)]
    for p in edge + _poses(office, 500, 1.0, seed=5):
        assert fast.read(p).tobytes() == slow.read(p).tobytes(), p
    hi = fast.params.max_range
    assert fast.read_list(Pose(x0 - 50.0, y0 - 50.0, 0.0)) == [hi] * 16  # off the grid: no echo at all


@needs_ext
@pytest.mark.parametrize("rays,cone", [(1, 0.0), (3, 20.0), (7, 40.0)])
def test_compiled_equals_numpy_for_other_cone_samplings(office, rays, cone):
    fast, slow = _pair(office, noise=SonarNoise(rays=rays, cone_deg=cone, specular_deg=60.0))
    for p in _poses(office, 800, 0.2, seed=rays):
        assert fast.read(p).tobytes() == slow.read(p).tobytes(), p


@needs_ext
def test_read_list_is_read_as_floats(office):
    a, _ = _pair(office, ideal=True)
    p = Pose(2.0, 0.3, 0.4)
    got = a.read_list(p)
    assert type(got) is list and all(type(v) is float for v in got)
    assert got == a.read(p).tolist()


@needs_ext
def test_a_whole_episode_is_the_same_on_both_paths(monkeypatch):
    world = load_world(ROOT / "worlds" / "short.yaml")
    rb = load_rulebase(ROOT / "rules" / "paper.yaml")

    def run():
        sim = Simulation.create(world, rb, seed=11)
        while not sim.done:
            sim.step()
        return sim

    fast = run()
    monkeypatch.setattr(sonar_model, "_Ring", None)
    slow = run()
    assert fast.sonar.compiled and not slow.sonar.compiled
    assert fast.outcome == slow.outcome == "goal"
    assert len(fast.samples) == len(slow.samples) > 10
    for s, t in zip(fast.samples, slow.samples):
        assert (s.t, s.pose, s.ranges, s.record.command) == (t.t, t.pose, t.ranges, t.record.command)


# -- the C side checks what it is given: a wrong table is an error, never a stray read ---------------

@needs_ext
def test_ring_rejects_bad_tables_and_arguments(office):
    sm = SonarModel(office.grid, office.sonar, np.random.default_rng(0))
    tb = sm.table
    h, w = office.grid.occ.shape
    nb, k, n = sm.n_bins, sm._k, 16
    mf = np.zeros((nb, 2, n * k))
    boff = np.zeros((nb, 2, n * k), dtype=np.int64)
    gains = np.zeros((3, nb * 32))
    dk = np.ascontiguousarray(tb.decode_k, dtype=np.int64)
    Ring = sonar_model._Ring
    ok = (mf, boff, tb.codes, tb.decode_t, dk, gains, nb, k, n, w, h, 0.1, 5.0)
    ring = Ring(*ok)
    # zero mounts, offsets and gains: every ray reads the stored range of cell (10, 10) in bin 0
    expect = min(max(float(tb.decode_t[tb.codes[10 * w + 10]]), 0.1), 5.0)
    assert ring.read(0, 10.25, 10.75, None) == [expect] * n
    assert ring.read(0, 10.25, 10.75, np.full(n, 1e9)) == [5.0] * n  # noise before the clip
    bad = {
        0: np.zeros((nb, 2, n * k - 1)),  # mount table too short
        1: boff.astype(np.int32),  # wrong integer width
        2: tb.codes[:-1],  # table too short for the grid
        3: tb.decode_t[:100],
        5: np.zeros((2, 7)),  # gains not 3 rows
    }
    for i, arr in bad.items():
        args = list(ok)
        args[i] = arr
        with pytest.raises(ValueError):
            Ring(*args)
    far = boff.copy()
    far[3, 0, 5] = nb * w * h  # a direction offset past the table's end
    with pytest.raises(ValueError, match="out of range"):
        Ring(mf, far, tb.codes, tb.decode_t, dk, gains, nb, k, n, w, h, 0.1, 5.0)
    neg = boff.copy()
    neg[0, 1, 0] = -1
    with pytest.raises(ValueError, match="out of range"):
        Ring(mf, neg, tb.codes, tb.decode_t, dk, gains, nb, k, n, w, h, 0.1, 5.0)
    with pytest.raises(ValueError, match="heading bin"):
        ring.read(nb, 10.0, 10.0, None)
    with pytest.raises(ValueError, match="heading bin"):
        ring.read(-1, 10.0, 10.0, None)
    with pytest.raises(ValueError, match="noise"):
        ring.read(0, 10.0, 10.0, np.zeros(n - 1))
    with pytest.raises(TypeError):
        ring.read(0, 10.0, 10.0)
