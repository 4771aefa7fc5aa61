"""On-disk cache of ray tables, so a world's table is built once per machine, not once per process.

Building the office world's table takes ~2.7 s (every cell x 360 directions); every `difnav sim`, each
`difnav compare` worker and `difnav emulate` paid it again. A cached table is memory-mapped read-only
and opened in well under 0.1 s (most of it checking its CRC); processes on one machine share its pages.

Where: ``$DIFNAV_CACHE_DIR`` if set (set to an empty string: no disk cache), else
``$XDG_CACHE_HOME/difnav/raytables``, else ``~/.cache/difnav/raytables``. A table is found by a digest of
everything it depends on: the grid's cells, resolution and origin, the bins, the range, the source of
raycast.py (so a change to how tables are built never meets an old table) and numpy's version; the
file's name also carries a CRC-32 of its contents, checked on load. Tables under MIN_BYTES are not cached (they build in well under a second); the folder is kept under
MAX_BYTES by removing the least recently used. The cache is an optimisation only: a folder that
cannot be written, or a file that is damaged, means the table is built as before, silently.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import zlib
from pathlib import Path

import numpy as np

#: Smaller tables are rebuilt rather than cached (bytes of codes).
MIN_BYTES = 8_000_000
#: The cache folder is pruned (least recently used first) to stay under this many bytes.
MAX_BYTES = 1_000_000_000

_SOURCE_DIGEST: list[str] = []


def cache_dir() -> Path | None:
    """The cache folder, or None when the cache is switched off (``DIFNAV_CACHE_DIR=""``)."""
    env = os.environ.get("DIFNAV_CACHE_DIR")
    if env is not None:
        return Path(env) if env.strip() else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "difnav" / "raytables"


def _builder_digest() -> str:
    if not _SOURCE_DIGEST:
        from difnav_cli.sim import raycast

        _SOURCE_DIGEST.append(hashlib.sha1(Path(raycast.__file__).read_bytes()).hexdigest())
    return _SOURCE_DIGEST[0]


def table_key(grid, n_bins: int, max_range: float) -> str:
    """Digest naming the table of ``grid`` with these settings (hex)."""
    h = hashlib.sha1()
    h.update(np.packbits(grid.occ).tobytes())
    h.update(repr((grid.occ.shape, float(grid.resolution), tuple(float(v) for v in grid.origin), int(n_bins),
                   float(max_range), _builder_digest(), np.__version__)).encode())
    return h.hexdigest()


def _crc(codes: np.ndarray) -> int:
    return zlib.crc32(memoryview(np.ascontiguousarray(codes)).cast("B"))


def load(key: str, size: int) -> np.ndarray | None:
    """The cached codes named ``key`` (read-only, memory-mapped), or None if absent or unusable.

    The file's name carries a CRC-32 of its contents, checked on every load (~50 ms for the office's
    70 MB, against ~2.7 s to build): a damaged file is removed and the table rebuilt.
    """
    folder = cache_dir()
    if folder is None:
        return None
    try:
        candidates = sorted(folder.glob(f"{key}-*.npy"))
    except OSError:
        return None
    for path in candidates:
        try:
            crc = int(path.stem.rsplit("-", 1)[1], 16)
            codes = np.load(path, mmap_mode="r", allow_pickle=False)
            ok = codes.dtype == np.uint16 and codes.shape == (size,) and _crc(codes) == crc
        except (OSError, ValueError, EOFError, IndexError):
            ok = False
        if not ok:
            _remove(path)
            continue
        try:
            os.utime(path)  # least recently used goes first when pruning
        except OSError:
            pass
        return np.asarray(codes)  # a plain ndarray view of the map: no memmap subclass on every gather
    return None


def store(key: str, codes: np.ndarray) -> Path | None:
    """Write ``codes`` under ``key`` (atomically: readers see the whole file or none); the path or None."""
    folder = cache_dir()
    if folder is None or codes.nbytes < MIN_BYTES:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{key}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.save(fh, np.ascontiguousarray(codes), allow_pickle=False)
            path = folder / f"{key}-{_crc(codes):08x}.npy"
            os.replace(tmp, path)
        except BaseException:
            _remove(Path(tmp))
            raise
        _prune(folder, keep=path)
        return path
    except OSError:
        return None


def _remove(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


def _prune(folder: Path, keep: Path) -> None:
    import time

    for p in folder.glob(".*.tmp"):  # left by a process killed while writing
        try:
            if p.stat().st_mtime < time.time() - 3600:
                _remove(p)
        except OSError:
            pass
    entries = []
    for p in folder.glob("*.npy"):
        try:
            st = p.stat()
        except OSError:
            continue
        entries.append((st.st_mtime, st.st_size, p))
    total = sum(e[1] for e in entries)
    for _, size, p in sorted(entries, key=lambda e: e[0]):
        if total <= MAX_BYTES:
            break
        if p != keep:
            _remove(p)
            total -= size
