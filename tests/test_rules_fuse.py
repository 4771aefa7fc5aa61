"""`difnav rules eval --fuse`: the DIF by hand on a situation whose covariances are exact."""

import json

import pytest
from typer.testing import CliRunner

from difnav_cli.cli.app import app

runner = CliRunner()
PROPOSALS = {"corridor": (0.3, 0.1), "point_to_point": (0.2, 0.5), "obstacle_avoidance": (0.05, -0.8),
             "wall_following": (0.25, 0.0)}


def _args(extra=()):
    args = ["rules", "eval", "rules/paper.yaml", "--d-min", "0.1", "--d-l", "3", "--d-r", "3", "--fuse", "--format", "json"]
    for name, (v, w) in PROPOSALS.items():
        args += ["--propose", f"{name}={v},{w}"]
    return args + list(extra)


def test_first_step_is_the_inverse_variance_mean():
    # d_min = 0.1 m: Table 1 row TS is all TB and Table 2 row TS is TB/TS/TB, so R3 = 0.01 and the
    # other three are exactly 100. From the prior Y(0) = 1e-6 the first fused output is, to ~1e-8,
    # sum(u_i / R_i) / sum(1 / R_i) in each channel (the scale v_max^2 or w_max^2 cancels).
    res = runner.invoke(app, _args())
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    weights = {"corridor": 1 / 100, "point_to_point": 1 / 100, "obstacle_avoidance": 1 / 0.01, "wall_following": 1 / 100}
    S = sum(weights.values())
    for k, ch in ((0, "v"), (1, "w")):
        expected = sum(weights[n] * PROPOSALS[n][k] for n in PROPOSALS) / S
        assert out["fused"][ch] == pytest.approx(expected, abs=1e-6)
    assert out["controllers"]["obstacle_avoidance"]["share_v"] == pytest.approx(100 / S, abs=1e-6)


def test_constant_inputs_converge_to_the_same_mean():
    res = runner.invoke(app, _args(["--steps", "50"]))
    out = json.loads(res.output)
    S = 100 + 0.03
    assert out["fused"]["w"] == pytest.approx((100 * -0.8 + 0.01 * (0.1 + 0.5 + 0.0)) / S, abs=1e-9)


@pytest.mark.parametrize("extra, needle", [
    (["--propose", "corridr=1,1"], "did you mean 'corridor'"),
])
def test_bad_proposals_are_one_line_errors(extra, needle):
    args = ["rules", "eval", "rules/paper.yaml", "--d-min", "1", "--d-l", "1", "--d-r", "1", "--fuse"] + extra
    res = runner.invoke(app, args)
    assert res.exit_code == 2 and needle in res.output


def test_fuse_needs_proposals_or_pose_and_goal():
    res = runner.invoke(app, ["rules", "eval", "rules/paper.yaml", "--d-min", "1", "--d-l", "1", "--d-r", "1", "--fuse"])
    assert res.exit_code == 2 and "--pose" in res.output


def test_pose_and_goal_drive_the_controllers():
    # Open space (everything at 3 m): point-to-point is trusted (R2 = TS), and with the goal straight
    # ahead it proposes w = 0, so the fused turn rate is ~0 and v is positive.
    res = runner.invoke(app, ["rules", "eval", "rules/paper.yaml", "--d-min", "3", "--d-l", "3", "--d-r", "3",
                              "--fuse", "--pose", "0,0,0", "--goal", "5,0", "--format", "json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["R"]["point_to_point"] == pytest.approx(0.01)
    assert out["controllers"]["point_to_point"]["w"] == pytest.approx(0.0, abs=1e-12)
    assert out["fused"]["v"] > 0.0
