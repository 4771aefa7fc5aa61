"""Run log: lines survive a crash; the reader rejects what is not a log with one clear line."""

import json
import math

import pytest

from difnav_cli.errors import DifnavError
from difnav_cli.runlog import RunLogWriter, read_log


def test_round_trip_and_flush_per_line(tmp_path):
    p = tmp_path / "run.jsonl"
    w = RunLogWriter(p)
    w.header(version="x", seed=3)
    w.step({"t": 0.0, "pose": [0, 0, 0], "x": math.inf})
    # Written before close: a crash here keeps both lines.
    lines = p.read_text().splitlines()
    assert len(lines) == 2 and json.loads(lines[1])["x"] is None
    w.summary(outcome="goal")
    w.close()
    log = read_log(p)
    assert log.header["seed"] == 3 and len(log.steps) == 1 and log.summary["outcome"] == "goal"
    assert not log.truncated


def test_truncated_last_line_is_skipped(tmp_path):
    p = tmp_path / "run.jsonl"
    p.write_text('{"type":"header"}\n{"type":"step","t":0}\n{"type":"step","t":0.1,"po')
    log = read_log(p)
    assert log.truncated and len(log.steps) == 1


@pytest.mark.parametrize("content, needle", [
    (b"", "empty"),
    (b"\xff\xfe\x00binary", "binary"),
    (b'{"a": 1}\n{"type":"step"}\n', "not a run log line"),
    (b"garbage\n{}\n", "invalid JSON"),
])
def test_bad_logs_give_one_line(tmp_path, content, needle):
    p = tmp_path / "bad.jsonl"
    p.write_bytes(content)
    with pytest.raises(DifnavError) as e:
        read_log(p)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_missing_and_directory(tmp_path):
    with pytest.raises(DifnavError, match="no such file"):
        read_log(tmp_path / "nope.jsonl")
    with pytest.raises(DifnavError, match="directory"):
        read_log(tmp_path)
