"""Sonar model: cone minimum against closed forms, range limits, noise statistics, specular, seeding."""

from __future__ import annotations

import math

import numpy as np
import pytest

from difnav_cli.geometry import Pose
from difnav_cli.params import SonarParams
from difnav_cli.sensing.sonar import SONAR_POSES
from difnav_cli.sim.grid import rasterise
from difnav_cli.sim.sonar_model import SonarModel, SonarNoise


@pytest.fixture(scope="module")
def corridor():
    # free space x -1..21, y -1..1 (a 2 m wide corridor, long enough that the ends are out of range)
    return rasterise(0.05, (-1.5, -1.5, 21.5, 1.5),
                     rects=[(-1.1, 1.0, 21.1, 1.1), (-1.1, -1.1, 21.1, -1.0),
                            (-1.1, -1.1, -1.0, 1.1), (21.0, -1.1, 21.1, 1.1)])


def cone_closed_form(pose: Pose, i: int, rays: int = 5, cone_deg: float = 30.0, max_range: float = 5.0):
    """Least distance over the cone's rays from sonar i to the corridor walls y = +-1 (closed form)."""
    x, y, h = SONAR_POSES[i]
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    ox, oy = pose.x + c * x - s * y, pose.y + s * x + c * y
    best = math.inf
    for j in range(rays):
        a = pose.theta + h + math.radians(cone_deg) * ((j + 0.5) / rays - 0.5)
        sa = math.sin(a)
        if sa > 1e-9:
            best = min(best, (1.0 - oy) / sa)
        elif sa < -1e-9:
            best = min(best, (-1.0 - oy) / sa)
    return min(max(best, 0.1), max_range)


@pytest.mark.parametrize("pose", [Pose(5.0, 0.0, 0.0), Pose(7.3, 0.21, 0.0), Pose(9.0, -0.3, math.radians(17.0)),
                                  Pose(4.0, 0.1, math.radians(-33.0))])
def test_ideal_ring_matches_closed_form(corridor, pose):
    sm = SonarModel(corridor, SonarNoise(), np.random.default_rng(0), ideal=True)
    got = sm.read(pose)
    for i in range(16):
        assert got[i] == pytest.approx(cone_closed_form(pose, i), abs=1e-9), i  # walls on cell faces: exact


def test_side_sonar_in_corridor_centre(corridor):
    sm = SonarModel(corridor, ideal=True)
    r = sm.read(Pose(5.0, 0.0, 0.0))
    # sonars 0 / 7 sit at y = +-0.136 m looking straight at the walls 1 m away; the 5-ray cone's
    # central ray is the shortest
    assert r[0] == pytest.approx(0.864, abs=1e-9)
    assert r[7] == pytest.approx(r[0], abs=1e-9)


def test_range_limits():
    g = rasterise(0.05, (-8.0, -8.0, 8.0, 8.0), rects=[(-8.0, -8.0, -7.9, -7.9)])
    sm = SonarModel(g, ideal=True, sonar=SonarParams(min_range=0.1, max_range=5.0))
    assert np.all(sm.read(Pose(0.0, 0.0, 0.3)) == 5.0)  # nothing within range: no echo
    g2 = rasterise(0.05, (-2.0, -2.0, 2.0, 2.0), rects=[(0.2, -2.0, 0.3, 2.0)])
    r = SonarModel(g2, ideal=True).read(Pose(0.0, 0.0, 0.0))
    assert r[3] == pytest.approx(0.1)  # the wall is 0.034 m from sonar 3: clamped to min_range


def test_noise_statistics(corridor):
    sigma, p = 0.02, 0.04
    sm = SonarModel(corridor, SonarNoise(range_sigma=sigma, dropout=p, specular_deg=90.0),
                    np.random.default_rng(7))
    ideal = SonarModel(corridor, ideal=True).read(Pose(5.0, 0.0, 0.0))
    reads = np.array([sm.read(Pose(5.0, 0.0, 0.0)) for _ in range(3000)])
    side = reads[:, 0]
    lost = side == 5.0
    n = len(side)
    assert abs(lost.mean() - p) < 4 * math.sqrt(p * (1 - p) / n)
    kept = side[~lost]
    assert abs(kept.mean() - ideal[0]) < 4 * sigma / math.sqrt(len(kept))
    assert abs(kept.std() - sigma) < 0.1 * sigma


def test_specular_loss_beyond_threshold():
    # one ray per sonar, no cone, the robot heading along the wall y = 1
    g = rasterise(0.05, (-1.5, -1.5, 21.5, 1.5), rects=[(-1.1, 1.0, 21.1, 1.1)])
    pose = Pose(5.0, 0.0, 0.0)
    spec = SonarModel(g, SonarNoise(range_sigma=0, dropout=0, specular_deg=75.0, rays=1, cone_deg=0.0))
    plain = SonarModel(g, SonarNoise(range_sigma=0, dropout=0, specular_deg=85.0, rays=1, cone_deg=0.0))
    # sonar 1 (heading 50 deg) meets it 40 deg from the normal: echoes under both thresholds
    w1 = (1.0 - 0.119) / math.sin(math.radians(50.0))
    assert spec.read(pose)[1] == pytest.approx(w1, abs=0.004)
    assert plain.read(pose)[1] == pytest.approx(w1, abs=0.004)
    # sonar 2 (heading 30 deg) meets it 60 deg from the normal; a 55 deg threshold loses it
    w2 = (1.0 - 0.078) / math.sin(math.radians(30.0))
    lossy = SonarModel(g, SonarNoise(range_sigma=0, dropout=0, specular_deg=55.0, rays=1, cone_deg=0.0))
    assert plain.read(pose)[2] == pytest.approx(w2, abs=0.004)
    assert lossy.read(pose)[2] == 5.0


def test_seeded_and_batch(corridor):
    nz = SonarNoise(range_sigma=0.02, dropout=0.05)
    a = SonarModel(corridor, nz, np.random.default_rng(42))
    b = SonarModel(corridor, nz, np.random.default_rng(42))
    poses = [Pose(3.0 + 0.1 * k, 0.05 * math.sin(k), 0.1 * k) for k in range(40)]
    assert all(np.array_equal(a.read(p), b.read(p)) for p in poses)
    ideal = SonarModel(corridor, ideal=True)
    many = ideal.read_many(np.array([[p.x, p.y, p.theta] for p in poses]))
    assert np.allclose(many, np.array([ideal.read(p) for p in poses]))


def test_edge_of_the_grid_reads_no_echo():
    g = rasterise(0.05, (0.0, 0.0, 3.0, 3.0), rects=[(2.0, 0.0, 2.1, 3.0)])
    sm = SonarModel(g, ideal=True)
    r = sm.read(Pose(0.05, 1.5, 0.0))  # the rear sonars' origins are off the grid
    assert r[12] == 5.0 and r[3] == pytest.approx(2.0 - 0.05 - 0.166, abs=0.02)


def test_describe_names_the_resolution(corridor):
    nz = SonarNoise(rays=3, cone_deg=20.0)
    sm = SonarModel(corridor, nz, sonar=SonarParams(min_range=0.1, max_range=4.0))
    line = sm.describe()
    h, w = corridor.occ.shape
    assert "\n" not in line and "0.05 m cells" in line and f"{w * h:,} cells" in line
    assert "3 rays per 20 deg cone" in line and "to 4.25 m" in line
    assert ("C extension" in line) == sm.compiled
    fields = sm.resolution()
    assert fields["cells"] == [w, h] and fields["rays_per_cone"] == 3 and fields["description"] == line


def test_any_heading_is_its_own_reading(corridor):
    # no heading bins: turning by a tenth of a degree moves the diagonal sonars' readings (the
    # walls are 1 m off, so 0.1 deg moves a 30-60 deg ray's hit by millimetres), in the closed form too
    sm = SonarModel(corridor, ideal=True)
    a = Pose(5.0, 0.0, math.radians(10.0))
    b = Pose(5.0, 0.0, math.radians(10.1))
    ra, rb = sm.read(a), sm.read(b)
    for i in (1, 2, 5, 6):
        assert ra[i] != rb[i]
        assert ra[i] == pytest.approx(cone_closed_form(a, i), abs=1e-9)
        assert rb[i] == pytest.approx(cone_closed_form(b, i), abs=1e-9)
