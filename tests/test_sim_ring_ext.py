"""The C extension (difnav_cli/sim/_ring.c) against the numpy paths: the same bits, and no bad index.

The numpy paths are themselves held to closed forms and brute force (test_sim_sonar.py,
test_sim_raycast.py, test_sim_grid.py); here the C loops must reproduce them exactly (same float
operations in the same order): the ring read from random poses with noise, near and beyond the
grid's edge, for other cone samplings, batched, and over a whole simulated episode; the ray march
alone; and the distance transform.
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
from difnav_cli.sim import grid as grid_mod, sonar_model
from difnav_cli.sim.grid import distance_transform, rasterise
from difnav_cli.sim.raycast import code_normals, march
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


def test_the_built_extension_is_not_older_than_its_source():
    # setup.py's build is optional: a failed rebuild after an edit of _ring.c leaves the old module
    # in place, and the tests would run against it. An in-place build older than the source is stale.
    if sonar_model._Ring is None:
        pytest.skip("C extension not built")
    import difnav_cli.sim._ring as ring

    built, src = Path(ring.__file__), ROOT / "difnav_cli" / "sim" / "_ring.c"
    if not src.exists() or built.parent != src.parent:
        pytest.skip("not an in-place build of this source tree")
    assert built.stat().st_mtime >= src.stat().st_mtime, "_ring.c changed since it was built: run `pip install -e .`"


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
    # margin 0: inside the grid, poses in walls or free space alike
    for p in _poses(office, 400, 0.0):
        a, b = fast.read(p), slow.read(p)
        assert a.tobytes() == b.tobytes(), p


@needs_ext
@pytest.mark.parametrize("ideal", [False, True])
def test_batched_read_equals_numpy_bit_for_bit(office, ideal):
    fast, slow = _pair(office, ideal=ideal)
    poses = np.array([[p.x, p.y, p.theta] for p in _poses(office, 4000, 0.5, seed=9)])
    a, b = fast.read_many(poses), slow.read_many(poses)
    assert a.shape == (4000, 16) and a.tobytes() == b.tobytes()
    # and one pose of the batch is the single read of that pose (noise aside)
    one = SonarModel(office.grid, office.sonar, ideal=True)
    assert one.read_many(poses[:50]).tobytes() == np.array([one.read(Pose(*p)) for p in poses[:50]]).tobytes()


@needs_ext
def test_compiled_march_equals_numpy_march(office):
    sm = SonarModel(office.grid, office.sonar)
    g = office.grid
    h, w = g.shape
    rng = np.random.default_rng(4)
    n = 20000
    ox, oy = rng.uniform(-5, w + 5, n), rng.uniform(-5, h + 5, n)
    th = rng.uniform(-np.pi, np.pi, n)
    th[:200] = rng.choice([0.0, np.pi / 2, np.pi, -np.pi / 2], 200)  # axis-parallel rays: u has a zero
    ux, uy = np.cos(th), np.sin(th)
    ux[:200] = np.rint(ux[:200])
    uy[:200] = np.rint(uy[:200])
    t, cell = np.empty(n), np.empty(n, dtype=np.int64)
    sm._ring.cast(ox, oy, ux, uy, t, cell)
    t2, cell2 = march(g.step_map.ravel(), w, h, sm._reach, ox, oy, ux, uy)
    assert t.tobytes() == t2.tobytes() and np.array_equal(cell, cell2)
    assert np.isfinite(t).mean() > 0.3  # most rays met something: the comparison has substance


@needs_ext
def test_compiled_edt_equals_numpy_edt():
    rng = np.random.default_rng(5)
    for shape, p in [((1, 1), 0.0), ((1, 1), 1.0), ((1, 37), 0.1), ((41, 1), 0.1), ((57, 83), 0.002),
                     ((57, 83), 0.05), ((120, 90), 0.3), ((64, 64), 0.0)]:
        occ = rng.random(shape) < p
        a = distance_transform(occ)
        b = distance_transform(occ, compiled=False)
        assert a.tobytes() == b.tobytes(), (shape, p)
    big = rasterise(0.05, (0, 0, 30, 20), rects=[(0, 9.95, 30, 10.05), (14.95, 0, 15.05, 20)]).occ
    assert distance_transform(big).tobytes() == distance_transform(big, compiled=False).tobytes()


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


# -- the C side checks what it is given: a wrong buffer is an error, never a stray read ------------

@needs_ext
def test_ring_rejects_bad_buffers_and_arguments(office):
    g = office.grid
    h, w = g.shape
    k, n = 5, 16
    field = g.step_map.ravel()
    codes = g.normal_codes.ravel()
    ntab = code_normals()
    geom = np.zeros((4, n * k))
    geom[2] = 1.0  # every ray along +x from the robot centre
    Ring = sonar_model._Ring
    ok = (field, codes, ntab, geom, w, h, k, n, 0.05, 105.0, 0.1, 5.0, -1.0)
    ring = Ring(*ok)
    # a pose in the open: every ray reads the grid cast along +x from it
    x, y = (1.0 - g.origin[0]) / 0.05, (0.0 - g.origin[1]) / 0.05
    t, _ = march(field, w, h, 105.0, np.array([x]), np.array([y]), np.array([1.0]), np.array([0.0]))
    expect = min(max(float(t[0]) * 0.05, 0.1), 5.0)
    assert ring.read(x, y, 1.0, 0.0, None) == [expect] * n
    assert ring.read(x, y, 1.0, 0.0, np.full(n, 1e9)) == [5.0] * n  # noise before the clip
    bad = [
        (0, field[:-1]),  # step map too short for the grid
        (0, g.clearance_map.ravel()),  # the float clearance map is not the step map
        (1, codes.astype(np.int16)),  # wrong item type
        (2, ntab[:, :100]),
        (3, np.zeros((4, n * k - 1))),  # ray geometry too short
    ]
    for i, arr in bad:
        args = list(ok)
        args[i] = arr
        with pytest.raises(ValueError):
            Ring(*args)
    for i, v in ((4, 0), (5, -3), (6, 17), (8, 0.0), (9, -1.0)):  # sizes, rays x sonars > 256, res, reach
        args = list(ok)
        args[i] = v
        with pytest.raises(ValueError):
            Ring(*args)
    with pytest.raises(ValueError, match="noise"):
        ring.read(x, y, 1.0, 0.0, np.zeros(n - 1))
    with pytest.raises(TypeError):
        ring.read(x, y, 1.0, 0.0)
    out = np.empty((3, n))
    xs = np.full(3, x)
    with pytest.raises(ValueError, match="out"):
        ring.read_many(xs, xs, xs, xs, None, np.empty((2, n)))
    with pytest.raises(ValueError, match="py"):
        ring.read_many(xs, xs[:2], xs, xs, None, out)
    with pytest.raises(ValueError, match="cell"):
        ring.cast(xs, xs, xs, xs, np.empty(3), np.empty(3, dtype=np.int32))
    # NaN or infinite poses are no echo, never an out-of-bounds read or an endless march
    assert ring.read(float("nan"), y, 1.0, 0.0, None) == [5.0] * n
    assert ring.read(x, y, float("nan"), 0.0, None) == [5.0] * n
    assert ring.read(float("inf"), y, 1.0, 0.0, None) == [5.0] * n
    with pytest.raises(ValueError):
        grid_mod._edt(np.zeros(10, dtype=bool), 3, 3, np.empty(9))
