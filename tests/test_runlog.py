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
    p.write_text('{"type":"header"}\n{"type":"step","t":0,"pose":[0,0,0]}\n{"type":"step","t":0.1,"po')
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


STEP = {"type": "step", "t": 0.1, "pose": [1.0, 2.0, 0.5], "sonar": [1.0] * 16, "clearance": 0.4,
        "controllers": {"corridor": {"R": 0.1, "share_v": 0.5, "share_w": 0.5},
                        "wall_following": {"R": 2.0, "share_v": 0.5, "share_w": 0.5}}}


def _log(tmp_path, *records):
    p = tmp_path / "run.jsonl"
    p.write_text("\n".join(r if isinstance(r, str) else json.dumps(r) for r in records) + "\n")
    return p


def _with(**changes):
    rec = json.loads(json.dumps(STEP))
    for key, value in changes.items():
        if value is ...:
            del rec[key]
        else:
            rec[key] = value
    return rec


def test_a_well_formed_step_and_the_optional_fields_left_out_are_accepted(tmp_path):
    # A live log has no clearance; a simulated one may carry a null clearance; neither is an error.
    # (each step later than the one before: repeated times are refused, issue 13)
    log = read_log(_log(tmp_path, {"type": "header"}, STEP, _with(t=STEP["t"] + 0.1, clearance=None),
                        _with(t=STEP["t"] + 0.2, clearance=..., sonar=...)))
    assert len(log.steps) == 3


@pytest.mark.parametrize("step, field", [
    (_with(pose=...), "pose"),
    (_with(pose="x"), "pose"),
    (_with(pose=[1.0, 2.0]), "pose"),
    (_with(pose=[1.0, "a", 0.0]), "pose"),
    (_with(pose=[True, 0.0, 0.0]), "pose"),
    (_with(t=...), "'t'"),
    (_with(t="0.1"), "'t'"),
    ('{"type":"step","t":NaN,"pose":[0,0,0]}', "'t'"),  # Python's json reads NaN: not a time
    (_with(sonar=[1.0] * 3), "sonar"),
    (_with(sonar=[1.0] * 15 + ["far"]), "sonar"),
    (_with(sonar=5), "sonar"),
    (_with(clearance="far"), "clearance"),
    (_with(controllers=[1, 2]), "controllers"),
    (_with(controllers={"corridor": 3}), "corridor"),
    (_with(controllers={"corridor": {"share_v": 1, "share_w": 1}}), "corridor"),
    (_with(controllers={"corridor": {"R": 1, "share_v": 1, "share_w": "all"}}), "share_w"),
], ids=lambda v: v if isinstance(v, str) and len(v) < 20 else None)
def test_a_step_with_a_missing_or_mistyped_field_is_one_line_naming_the_line(tmp_path, step, field):
    p = _log(tmp_path, {"type": "header"}, STEP, step, STEP)
    with pytest.raises(DifnavError) as e:
        read_log(p)
    msg = str(e.value)
    assert msg.startswith(f"{p}:3: ") and field in msg and "\n" not in msg and e.value.exit_code == 1


def test_controllers_must_be_the_same_on_every_step(tmp_path):
    # The plot indexes every step by the first step's controller names.
    other = _with(controllers={"corridor": {"R": 1, "share_v": 1, "share_w": 1}})
    for second in (other, _with(controllers=...)):
        p = _log(tmp_path, STEP, second)
        with pytest.raises(DifnavError) as e:
            read_log(p)
        assert str(e.value).startswith(f"{p}:2: ") and "controllers" in str(e.value)


@pytest.mark.parametrize("record, field", [
    ({"type": "header", "world": 5}, "world"),
    ({"type": "header", "port": ["/dev/ttyS0"]}, "port"),
    ({"type": "header", "mode": 1}, "mode"),
    ({"type": "header", "goal": "home"}, "goal"),
    ({"type": "header", "goal": [1.0]}, "goal"),
    ({"type": "summary", "outcome": 3}, "outcome"),
])
def test_header_and_summary_fields_of_the_wrong_type_name_the_line(tmp_path, record, field):
    p = _log(tmp_path, STEP, record)
    with pytest.raises(DifnavError) as e:
        read_log(p)
    assert str(e.value).startswith(f"{p}:2: ") and field in str(e.value) and e.value.exit_code == 1
