"""`difnav worlds check`: exit codes and messages through typer's runner."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from difnav_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def test_check_shipped_worlds_ok():
    res = runner.invoke(app, ["worlds", "check", str(ROOT / "worlds" / "office.yaml"), str(ROOT / "worlds" / "short.yaml")])
    assert res.exit_code == 0, res.output
    assert "office.yaml: ok" in res.output
    line = [ln for ln in res.output.splitlines() if "office.yaml" in ln][0]
    length = float(line.split("shortest path ")[1].split(" m")[0])
    assert 15.0 < length < 16.0


def test_check_broken_world_exit_1_with_positions(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("start: {x: 0, y: 0, heading_deg: 0}\ngoal: {x: 3, y: 0}\nobstacles:\n  - rect: [1, 1, 0]\n")
    res = runner.invoke(app, ["worlds", "check", str(bad)])
    assert res.exit_code == 1
    assert f"{bad}:4:11: error[E004]" in res.output
    assert "Traceback" not in res.output


def test_check_start_in_obstacle_and_no_path(tmp_path):
    inside = tmp_path / "inside.yaml"
    inside.write_text("start: {x: 1.05, y: 0, heading_deg: 0}\ngoal: {x: 3, y: 0}\nobstacles:\n  - rect: [1, -1, 1.1, 1]\n")
    res = runner.invoke(app, ["worlds", "check", str(inside)])
    assert res.exit_code == 1 and f"{inside}:1:8: error[E202]" in res.output and "inside an obstacle" in res.output
    closed = tmp_path / "closed.yaml"
    closed.write_text("start: {x: 0, y: 0, heading_deg: 0}\ngoal: {x: 3, y: 0}\nbounds: [-1, -2, 4, 2]\n"
                      "obstacles:\n  - rect: [1.5, -2, 1.6, 2]\n")
    res = runner.invoke(app, ["worlds", "check", str(closed)])
    assert res.exit_code == 1 and "E203" in res.output and "no collision-free path" in res.output


def test_check_missing_file_exit_2(tmp_path):
    res = runner.invoke(app, ["worlds", "check", str(tmp_path / "nope.yaml")])
    assert res.exit_code == 2
    assert "E000" in res.output


def test_schema_command_prints_json():
    import json

    res = runner.invoke(app, ["worlds", "schema"])
    assert res.exit_code == 0
    assert json.loads(res.output)["required"] == ["start", "goal"]
