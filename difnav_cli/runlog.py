"""Run logs: JSON Lines, one record per line, flushed as the run goes.

Records (``"type"`` field): one ``header`` (difnav version, rules file, world or port, seed,
parameters), one ``step`` per control cycle (see README "Run log format"), and one ``summary`` at the
end (indexes and outcome). A crash loses at most the line being written; the reader skips a
truncated last line, so ``difnav report`` works on the log of a run that died.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from difnav_cli.errors import DifnavError


def _clean(obj: Any) -> Any:
    # JSON has no inf/nan: a sonar's "no echo" is stored as its max range upstream; anything left
    # non-finite becomes null so every line stays strict JSON.
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def record_to_log(rec: Any) -> dict:
    """The per-cycle fields of a StepRecord in the run-log format (README "Run log format").

    features (m, m^2); per controller {v, w (m/s, rad/s), R (unscaled), R_v, R_w (as the filter used
    them), share_v, share_w}; fusion {strategy internals, e.g. v/w: {Y_prior, Y}}; fused and command
    {v, w}; distance_to_goal (m); goal_reached.
    """
    f = rec.features
    controllers = {}
    for i, name in enumerate(rec.names):
        v, w = rec.proposals[i]
        controllers[name] = {"v": v, "w": w, "R": rec.R[i], "R_v": rec.R_v[i], "R_w": rec.R_w[i],
                             "share_v": rec.share_v[i], "share_w": rec.share_w[i]}
    return {
        "features": {"d_min": f.d_min, "d_l": f.d_l, "d_r": f.d_r, "side_product": f.side_product,
                     "side_min": f.side_min},
        "controllers": controllers,
        "prior_share": {"v": rec.prior_share_v, "w": rec.prior_share_w},
        "fusion": rec.fusion_extra,
        "fused": {"v": rec.fused[0], "w": rec.fused[1]},
        "command": {"v": rec.command[0], "w": rec.command[1]},
        "distance_to_goal": rec.distance_to_goal,
        "goal_reached": rec.goal_reached,
    }


class RunLogWriter:
    """Appends records to a JSONL file, flushing each line. Use as a context manager."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        try:
            self._fh: IO[str] | None = open(self.path, "w", encoding="utf-8")
        except OSError as exc:
            raise DifnavError(f"{self.path}: cannot write the run log: {exc.strerror or exc}") from None
        self.lines = 0

    def write(self, record: dict) -> None:
        if self._fh is None:
            return
        self._fh.write(json.dumps(_clean(record), separators=(",", ":")) + "\n")
        self._fh.flush()
        self.lines += 1

    def header(self, **fields: Any) -> None:
        self.write({"type": "header", **fields})

    def step(self, record: dict) -> None:
        self.write({"type": "step", **record})

    def summary(self, **fields: Any) -> None:
        self.write({"type": "summary", **fields})

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> "RunLogWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class RunLog:
    """A parsed run log. ``truncated`` is True if the last line was cut (the run died mid-write)."""

    header: dict | None = None
    steps: list[dict] = field(default_factory=list)
    summary: dict | None = None
    truncated: bool = False


def read_log(path: str | os.PathLike) -> RunLog:
    """Read a run log; raise DifnavError (one line) if the file is missing or not a difnav log."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DifnavError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise DifnavError(f"{p}: is a directory, not a run log") from None
    except UnicodeDecodeError:
        raise DifnavError(f"{p}: not a run log (binary data)", exit_code=1) from None
    except OSError as exc:
        raise DifnavError(f"{p}: cannot read: {exc.strerror or exc}") from None
    log = RunLog()
    lines = text.splitlines()
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            if n == len(lines):
                log.truncated = True
                break
            raise DifnavError(f"{p}:{n}: not a run log line (invalid JSON)", exit_code=1) from None
        kind = rec.get("type") if isinstance(rec, dict) else None
        if kind == "header":
            log.header = rec
        elif kind == "step":
            log.steps.append(rec)
        elif kind == "summary":
            log.summary = rec
        else:
            raise DifnavError(f"{p}:{n}: not a run log line (no 'type' header/step/summary)", exit_code=1)
    if log.header is None and not log.steps:
        raise DifnavError(f"{p}: empty or not a difnav run log", exit_code=1)
    return log
