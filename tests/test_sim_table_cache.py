"""The ray tables' disk cache: a cached table is the built table bit for bit; a damaged, stale or
unwritable cache falls back to building, silently; the cache stays within its size."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from difnav_cli.sim import raycast, table_cache
from difnav_cli.sim.grid import rasterise

ROOT = Path(__file__).resolve().parents[1]


def _grid(shift=0.0, res=0.05):
    # 8 m x 3.5 m with walls and a box: big enough (>= MIN_BYTES of codes) to be cached
    return rasterise(res, (-0.5, -0.5, 7.5, 3.0),
                     rects=[(-0.4, -0.4, 7.4, -0.3), (-0.4, 2.8, 7.4, 2.9), (3.0 + shift, 1.0, 3.6 + shift, 1.6)])


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DIFNAV_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setattr(raycast, "_TABLES", type(raycast._TABLES)())  # this process's tables: none
    return tmp_path / "c"


def _no_build(monkeypatch):
    def refuse(self, grid, angles):
        raise AssertionError("built although cached")
    monkeypatch.setattr(raycast.RayTable, "_build", refuse)


def test_a_cached_table_is_the_built_table(cache, monkeypatch):
    g = _grid()
    assert g.occ.size * 360 * 2 >= table_cache.MIN_BYTES
    built = raycast.ray_table(g)
    files = list(cache.glob("*.npy"))
    assert len(files) == 1
    monkeypatch.setattr(raycast, "_TABLES", type(raycast._TABLES)())
    _no_build(monkeypatch)
    loaded = raycast.ray_table(g)
    assert loaded is not built and not loaded.codes.flags.writeable
    assert loaded.codes.tobytes() == built.codes.tobytes()
    for name in ("decode_t", "decode_k", "dirs", "smooth_normals"):
        assert np.array_equal(getattr(loaded, name), getattr(built, name))
    assert loaded.range_q == built.range_q and loaded.cap == built.cap


def test_another_process_opens_the_table_instead_of_building_it(cache):
    g = _grid()
    raycast.ray_table(g)
    code = ("import sys, time; sys.path.insert(0, %r)\n"
            "from difnav_cli.sim import raycast\n"
            "from difnav_cli.sim.grid import rasterise\n"
            "raycast.RayTable._build = lambda *a: sys.exit(7)\n"
            "g = rasterise(0.05, (-0.5, -0.5, 7.5, 3.0), rects=[(-0.4, -0.4, 7.4, -0.3), (-0.4, 2.8, 7.4, 2.9),"
            " (3.0, 1.0, 3.6, 1.6)])\n"
            "print(raycast.ray_table(g).codes.sum())\n") % str(ROOT)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=dict(os.environ), timeout=60)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) == int(raycast.ray_table(g).codes.sum())


def test_the_key_follows_everything_the_table_depends_on():
    g = _grid()
    k = table_cache.table_key(g, 360, 5.0)
    assert k == table_cache.table_key(_grid(), 360, 5.0)
    others = {table_cache.table_key(_grid(shift=0.05), 360, 5.0), table_cache.table_key(_grid(res=0.04), 360, 5.0),
              table_cache.table_key(g, 180, 5.0), table_cache.table_key(g, 360, 4.0)}
    assert k not in others and len(others) == 4


def _flip_one_byte(p):
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0x01  # same size and header: only the contents' CRC can tell
    p.write_bytes(bytes(data))


def test_a_damaged_or_wrong_file_is_rebuilt(cache, monkeypatch):
    g = _grid()
    built = raycast.ray_table(g)
    key = table_cache.table_key(g, built.n_bins, built.max_range)
    for damage in (lambda p: p.write_bytes(p.read_bytes()[:1000]),  # truncated
                   lambda p: p.write_bytes(b"not a numpy file at all"),
                   lambda p: np.save(p, np.zeros(10, dtype=np.uint16)),  # wrong size
                   lambda p: np.save(p, built.codes.astype(np.int32)),  # wrong type
                   _flip_one_byte,  # one bit of one range code
                   lambda p: p.rename(p.with_name(f"{key}-nothex.npy"))):  # a name without a CRC
        (path,) = cache.glob("*.npy")
        damage(path)
        monkeypatch.setattr(raycast, "_TABLES", type(raycast._TABLES)())
        again = raycast.ray_table(g)
        assert again.codes.tobytes() == built.codes.tobytes()
        assert len(list(cache.glob("*.npy"))) == 1  # the damaged file went, the rebuilt one came
        assert table_cache.load(key, built.codes.size) is not None  # rewritten whole


def test_no_cache_folder_or_an_unwritable_one_still_gives_the_table(tmp_path, monkeypatch):
    g = _grid()
    monkeypatch.setattr(raycast, "_TABLES", type(raycast._TABLES)())
    monkeypatch.setenv("DIFNAV_CACHE_DIR", "")
    assert table_cache.cache_dir() is None
    ref = raycast.ray_table(g)
    blocker = tmp_path / "file"
    blocker.write_text("a file where the folder should be")
    monkeypatch.setenv("DIFNAV_CACHE_DIR", str(blocker / "sub"))
    monkeypatch.setattr(raycast, "_TABLES", type(raycast._TABLES)())
    assert raycast.ray_table(g).codes.tobytes() == ref.codes.tobytes()
    assert table_cache.store("k", ref.codes) is None
    assert not list(tmp_path.glob("**/*.npy"))


def test_small_tables_are_not_cached(cache):
    small = rasterise(0.05, (0.0, 0.0, 2.0, 2.0), rects=[(0.5, 0.5, 1.0, 1.0)])
    raycast.ray_table(small)
    assert small.occ.size * 360 * 2 < table_cache.MIN_BYTES and not list(cache.glob("*.npy"))


def test_the_folder_is_pruned_least_recently_used_first(cache, monkeypatch):
    monkeypatch.setattr(table_cache, "MIN_BYTES", 0)
    monkeypatch.setattr(table_cache, "MAX_BYTES", 3500)  # room for three of the 1,128-byte files below
    a = np.arange(500, dtype=np.uint16)
    for i, key in enumerate(("k1", "k2", "k3")):
        path = table_cache.store(key, a)
        os.utime(path, (1000 + i, 1000 + i))
    table_cache.load("k1", 500)  # used now: the most recent
    table_cache.store("k4", a)
    assert sorted(p.stem.split("-")[0] for p in cache.glob("*.npy")) == ["k1", "k3", "k4"]
    assert table_cache.load("k2", 500) is None and np.array_equal(table_cache.load("k4", 500), a)
