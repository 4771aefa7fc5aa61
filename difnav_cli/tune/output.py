"""The tuned rule base: the input file with the best trial's values changed in place and a header.

Written whole to a temporary file beside ``--out`` and renamed over it, so the file on disk is always a
complete rule base: the one of the best trial so far (rewritten whenever a trial beats it), which a
Ctrl-C, a SIGTERM or even a kill -9 leave behind.
"""

from __future__ import annotations

import datetime as _dt
import os
import tempfile
from pathlib import Path
from typing import Mapping, Sequence

from difnav_cli.errors import DifnavError
from difnav_cli.tune import objective as obj


def header_lines(*, study: str, storage: str, trial: int | None, trials: int, worlds: Sequence[str],
                 seeds: Sequence[int], best: Mapping, start: Mapping, values: Mapping,
                 starts: Mapping, holdout: str = "") -> list[str]:
    """The header comment: the study, the training set, the score beside the start's, what changed."""
    names = ", ".join(Path(w).stem for w in worlds)
    seed_text = f"{seeds[0]}..{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
    lines = [f"difnav tune: best of {trials} trials: "
             + (f"trial {trial}" if trial is not None else "the input file (no trial beat it)")
             + f"; study '{study}' in {storage}",
             f"written {_dt.datetime.now().astimezone().strftime('%Y-%m-%d %H:%M %Z')}",
             f"trained on {names}, seeds {seed_text} ({len(worlds) * len(seeds)} episodes a trial)",
             f"score: {obj.describe(best, start)}; the input file: {obj.describe(start, start)}",
             "  (S = mean of the five Table 3 indexes relative to the input file's; lower is better)"]
    if holdout:
        lines.append(f"hold-out: {holdout}")
    changed = [f"{k} {_short(starts.get(k))} -> {_short(v)}" for k, v in values.items() if starts.get(k) != v]
    lines.append("changed: " + ("; ".join(changed) if changed else "nothing"))
    return lines


def _short(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def tuned_text(text: str, values: Mapping, header: Sequence[str], path: str) -> str:
    from difnav_cli.tune.yamledit import set_values, with_header

    return with_header(set_values(text, values, path), header)


def write_atomic(path: Path, text: str) -> None:
    """``text`` to ``path`` whole or not at all (DifnavError, exit 2, on a full disk or no permission)."""
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=str(path.parent or "."))
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise DifnavError(f"{path}: cannot write the tuned rule base: {exc.strerror or exc}", exit_code=2) from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
