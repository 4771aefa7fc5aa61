"""`difnav rules eval`: the fusion options (--propose, --pose, --goal, --steps) need --fuse, as the help
and the README say; without it, or incomplete, they are one-line usage errors (exit 2), never ignored."""

import json

import pytest
from typer.testing import CliRunner

from difnav_cli.cli.app import app

runner = CliRunner()
SITUATION = ["rules", "eval", "rules/paper.yaml", "--d-min", "3", "--d-l", "3", "--d-r", "3"]
PROPOSE = ["--propose", "corridor=0.3,0", "--propose", "point_to_point=0.3,0",
           "--propose", "obstacle_avoidance=0.1,0", "--propose", "wall_following=0.3,0"]


def run(*extra):
    return runner.invoke(app, SITUATION + list(extra))


def one_error_line(res) -> str:
    assert res.exit_code == 2, res.output
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("difnav: error: "), res.stderr
    return lines[0]


@pytest.mark.parametrize("extra, named", [
    (["--pose", "0,0,0", "--goal", "3,1"], "--pose, --goal"),
    (["--goal", "1,1"], "--goal"),
    (["--pose", "0,0,0"], "--pose"),
    (["--steps", "5"], "--steps"),
    (PROPOSE, "--propose"),
])
def test_fusion_options_without_fuse_are_usage_errors(extra, named):
    line = one_error_line(run(*extra))
    assert f"{named}: only used with --fuse" in line
    # the old message blamed --fuse although it was not given
    assert "--fuse needs" not in line


@pytest.mark.parametrize("extra, needle", [
    (["--pose", "0,0,0"], "--pose needs --goal"),
    (["--goal", "1,1"], "--goal needs --pose"),
    (["--steps", "3"], "--fuse needs either --propose"),
    (PROPOSE + ["--pose", "0,0,0", "--goal", "3,1"], "not both"),
    (PROPOSE + ["--goal", "3,1"], "not both"),
])
def test_incomplete_or_conflicting_fusion_inputs_are_usage_errors(extra, needle):
    assert needle in one_error_line(run("--fuse", *extra))


def test_without_fuse_only_the_supervisor_runs():
    res = run("--format", "json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert set(out) == {"features", "R", "fired"}


def test_steps_are_used_with_fuse():
    res = run("--fuse", "--pose", "0,0,0", "--goal", "5,0", "--steps", "4", "--format", "json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["steps"] == 4


def test_default_is_one_step():
    res = run("--fuse", *PROPOSE, "--format", "json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["steps"] == 1


def test_help_says_the_fusion_options_need_fuse():
    text = " ".join(runner.invoke(app, ["rules", "eval", "--help"], terminal_width=200).output.split())
    for option in ("--propose", "--pose", "--goal", "--steps"):
        assert f"{option} " in text
    assert text.count("With --fuse") >= 4, text


def test_a_controller_proposed_twice_is_a_usage_error():
    # the last value silently won (fused v 0.2141 became 0.1787 in the QA report)
    res = runner.invoke(app, ["rules", "eval", "rules/paper.yaml", "--d-min", "0.8", "--d-l", "1.0", "--d-r", "1.2",
                              "--fuse", "--propose", "corridor=0.3,0", "--propose", "point_to_point=0.3,0",
                              "--propose", "obstacle_avoidance=0.1,0", "--propose", "wall_following=0.2,0",
                              "--propose", "corridor=0.1,0"])
    assert res.exit_code == 2 and "--propose: corridor given more than once" in res.output, res.output
