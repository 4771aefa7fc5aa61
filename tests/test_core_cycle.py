"""One control cycle (DESIGN §1): the record, goal handling, limits, supervisor order, from_rulebase, and a
closed loop down an ideal corridor with the shipped rule base."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import difnav_cli.controllers  # noqa: F401
import difnav_cli.fusion  # noqa: F401
from difnav_cli.controllers.base import CONTROLLERS
from difnav_cli.cycle import ControlCycle, StepRecord
from difnav_cli.errors import DifnavError
from difnav_cli.fusion.base import FUSIONS
from difnav_cli.geometry import Pose
from difnav_cli.params import RobotParams, SonarParams
from test_core_controllers import corridor_walls, unicycle
from test_core_features import MAX, ring_ranges

ROOT = Path(__file__).resolve().parent.parent
NAMES = ("corridor", "point_to_point", "obstacle_avoidance", "wall_following")
ROBOT = RobotParams()


class FixedSupervisor:
    """Test double: constant covariances, in its own name order; records what it was asked."""

    def __init__(self, names=NAMES, R=(0.01, 100.0, 100.0, 1.0)):
        self.names = tuple(names)
        self.R = tuple(R)
        self.calls = []

    def covariances(self, d_min, side_product, side_min):
        self.calls.append((d_min, side_product, side_min))
        return self.R


def build(supervisor=None, names=NAMES, robot=ROBOT, sonar=SonarParams()):
    ctrls = [(n, CONTROLLERS.get(n)(CONTROLLERS.get(n).Params(), robot)) for n in names]
    dif = FUSIONS.get("dif")(FUSIONS.get("dif").Params(), robot)
    return ControlCycle(supervisor or FixedSupervisor(), ctrls, dif, robot, sonar)


CORRIDOR = ring_ranges(corridor_walls(0.2, 0.1))


def test_record_contents():
    sup = FixedSupervisor()
    cyc = build(sup)
    rec = cyc.step(CORRIDOR, Pose(0.0, 0.2, 0.1), (10.0, 0.0))
    assert isinstance(rec, StepRecord)
    # every field present, the optional ones included
    assert len(rec) == len(StepRecord._fields) and len(rec.features) == len(type(rec.features)._fields)
    assert rec.features.left_wall is not None and len(rec.features.left_wall) == 2
    f = rec.features
    assert sup.calls == [(f.d_min, f.side_product, f.side_min)]
    assert rec.names == NAMES and len(rec.proposals) == 4
    assert rec.R == sup.R
    assert rec.R_v == pytest.approx([r * 0.09 for r in sup.R])
    assert rec.R_w == pytest.approx(sup.R)
    assert sum(rec.share_v) + rec.prior_share_v == pytest.approx(1.0)
    assert sum(rec.share_w) + rec.prior_share_w == pytest.approx(1.0)
    # first cycle: the prior (1e-6) barely weighs, shares are 1/R over the total
    S = sum(1.0 / r for r in sup.R)
    assert rec.share_w == pytest.approx([(1.0 / r) / S for r in sup.R], rel=1e-5)
    assert rec.fused == pytest.approx((sum(p[0] / r for p, r in zip(rec.proposals, sup.R)) / S,
                                       sum(p[1] / r for p, r in zip(rec.proposals, sup.R)) / S), rel=1e-5)
    assert set(rec.fusion_extra) == {"v", "w"}
    assert rec.distance_to_goal == pytest.approx(math.hypot(10.0, 0.2))
    assert not rec.goal_reached
    # from rest the command is acceleration-limited: a_v T = 0.03 m/s, a_w T = 0.1745 rad/s
    assert abs(rec.command[0]) <= 0.03 + 1e-12 and abs(rec.command[1]) <= math.radians(10) + 1e-12
    json.dumps(rec.to_log())


def test_goal_reached_gives_zero_command_and_flag():
    cyc = build()
    for _ in range(5):
        cyc.step(CORRIDOR, Pose(0.0, 0.0, 0.0), (10.0, 0.0))
    rec = cyc.step(CORRIDOR, Pose(9.95, 0.0, 0.0), (10.0, 0.0))
    assert rec.goal_reached and rec.command == (0.0, 0.0)
    assert rec.distance_to_goal == pytest.approx(0.05)
    rec = cyc.step(CORRIDOR, Pose(9.0, 0.0, 0.0), (10.0, 0.0))  # left the goal: from rest again
    assert not rec.goal_reached and abs(rec.command[0]) <= 0.03 + 1e-12


def test_supervisor_order_is_mapped_to_controller_order():
    R_by_name = {"corridor": 0.01, "point_to_point": 100.0, "obstacle_avoidance": 10.0, "wall_following": 1.0}
    rev = tuple(reversed(NAMES))
    a = build(FixedSupervisor(NAMES, [R_by_name[n] for n in NAMES]))
    b = build(FixedSupervisor(rev, [R_by_name[n] for n in rev]))
    ra = a.step(CORRIDOR, Pose(0.0, 0.2, 0.1), (10.0, 0.0))
    rb = b.step(CORRIDOR, Pose(0.0, 0.2, 0.1), (10.0, 0.0))
    assert rb.R == ra.R == tuple(R_by_name[n] for n in NAMES)
    assert rb.fused == ra.fused


def test_unknown_controller_name_is_a_clear_error():
    with pytest.raises(DifnavError, match="controller 'wall_following' has no covariance"):
        build(FixedSupervisor(NAMES[:3], (1.0, 1.0, 1.0)))


def test_reset_repeats_the_first_record():
    cyc = build()
    first = cyc.step(CORRIDOR, Pose(0.0, 0.2, 0.1), (10.0, 0.0))
    for _ in range(3):
        cyc.step([1.0] * 16, Pose(1.0, 0.0, 0.0), (10.0, 0.0))
    cyc.reset()
    again = cyc.step(CORRIDOR, Pose(0.0, 0.2, 0.1), (10.0, 0.0))
    assert again.command == first.command and again.fused == first.fused and again.R == first.R


def test_dropout_hold_is_applied():
    cyc = build()
    cyc.step([1.0] * 16, Pose(0.0, 0.0, 0.0), (10.0, 0.0))
    ranges = [1.0] * 16
    ranges[3] = MAX  # dropout
    rec = cyc.step(ranges, Pose(0.0, 0.0, 0.0), (10.0, 0.0))
    assert rec.features.ranges[3] == 1.0 and rec.features.d_min == 1.0


def test_bad_ring_length():
    with pytest.raises(ValueError, match="expected 16 sonar ranges"):
        build().step([1.0] * 8, Pose(0.0, 0.0, 0.0), (1.0, 0.0))


# --- with the shipped rule base -----------------------------------------------------------------

def paper_cycle():
    rulebase = pytest.importorskip("difnav_cli.config.rulebase")
    path = ROOT / "rules" / "paper.yaml"
    if not path.exists():
        pytest.skip("rules/paper.yaml not present")
    return ControlCycle.from_rulebase(rulebase.load_rulebase(path))


def test_from_rulebase_builds_the_paper_cycle():
    cyc = paper_cycle()
    assert set(cyc.names) == set(NAMES)
    assert cyc.fusion.names == cyc.names
    rec = cyc.step(ring_ranges(corridor_walls(0.0, 0.0)), Pose(0.0, 0.0, 0.0), (10.0, 0.0))
    f = rec.features
    # centred in a 2 m corridor: d_min = (1 - 0.119)/sin 50 deg = 1.150 m (M 0.7, B 0.3) and
    # d_l d_r = 0.864^2 = 0.746 m^2 (S 0.40, M 0.60): Table 1 gives TS in all four cells -> R1 = 0.01
    assert f.d_min == pytest.approx((1.0 - 0.119) / math.sin(math.radians(50)))
    assert f.side_product == pytest.approx(0.864 ** 2)
    assert rec.R[cyc.names.index("corridor")] == pytest.approx(0.01)
    sup = cyc.supervisor.covariances(f.d_min, f.side_product, f.side_min)
    assert rec.R == tuple(sup[cyc.supervisor.names.index(n)] for n in cyc.names)


def test_paper_cycle_drives_down_an_ideal_corridor_to_the_goal():
    cyc = paper_cycle()
    pose = Pose(0.0, 0.4, 0.3)
    goal = (12.0, 0.0)
    T = ROBOT.period
    for _ in range(800):
        rec = cyc.step(ring_ranges(corridor_walls(pose.y, pose.theta)), pose, goal)
        if rec.goal_reached:
            break
        pose = unicycle(pose, rec.command[0], rec.command[1], T)
        assert abs(pose.y) < 1.0 - ROBOT.radius
    assert rec.goal_reached
    assert rec.command == (0.0, 0.0)
