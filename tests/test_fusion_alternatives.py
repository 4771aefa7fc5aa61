"""The alternative fusion strategies of DESIGN §8: closed forms, hand-computed cases and invariants.

Expected numbers come from the methods' definitions (weighted means, nearest grid points, arg-max over
hand-derived satisficing sets), never from running the code under test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from difnav_cli.errors import DifnavError
from difnav_cli.fusion import FUSIONS
from difnav_cli.params import RobotParams

ROBOT = RobotParams()  # v_max 0.3 m/s, w_max 1.0 rad/s
NAMES4 = ("corridor", "point_to_point", "obstacle_avoidance", "wall_following")
ALTERNATIVES = ("weighted_sum", "damn", "blend", "mobc", "priority")
SINGLETONS = {"TS": 0.01, "S": 0.1, "M": 1.0, "B": 10.0, "TB": 100.0}
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def make(name, names=NAMES4, **overrides):
    cls = FUSIONS.get(name)
    strategy = cls(cls.Params(**overrides), ROBOT)
    strategy.names = tuple(names)
    return strategy


# --- hypothesis inputs: n controllers with proposals inside the limits and R across the singletons' span

@st.composite
def situations(draw, n_min=1, n_max=4):
    n = draw(st.integers(n_min, n_max))
    # no subnormals: the test's own hull (cross products of them underflow to 0) dropped a vertex of a
    # proposal set holding -4.9e-324 and called a point inside the triangle outside it
    v = draw(st.lists(st.floats(-0.1, 0.3, allow_subnormal=False), min_size=n, max_size=n))
    w = draw(st.lists(st.floats(-1.0, 1.0, allow_subnormal=False), min_size=n, max_size=n))
    log_r = draw(st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n))
    return np.column_stack([v, w]), 10.0 ** np.asarray(log_r)


def names_for(n):
    return NAMES4[:n]


# --- independent helpers (test-side maths)

def inverse_variance_mean(P, R):
    num_v = sum(p[0] / r for p, r in zip(P, R))
    num_w = sum(p[1] / r for p, r in zip(P, R))
    den = sum(1.0 / r for r in R)
    return num_v / den, num_w / den


def convex_hull(points):
    """Andrew's monotone chain; counter-clockwise hull vertices."""
    pts = sorted(set(map(tuple, points)))
    if len(pts) <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def in_hull(point, points, eps=1e-9):
    P = np.asarray(points)
    x, y = point
    if not (P[:, 0].min() - eps <= x <= P[:, 0].max() + eps and P[:, 1].min() - eps <= y <= P[:, 1].max() + eps):
        return False
    hull = convex_hull(P)
    if len(hull) <= 2:
        if len(hull) == 1:
            return True
        (ax, ay), (bx, by) = hull
        return abs((bx - ax) * (y - ay) - (by - ay) * (x - ax)) <= eps
    for (ax, ay), (bx, by) in zip(hull, hull[1:] + hull[:1]):
        if (bx - ax) * (y - ay) - (by - ay) * (x - ax) < -eps:
            return False
    return True


# --- registration and parameters

def test_all_alternatives_registered():
    for name in ALTERNATIVES:
        assert name in FUSIONS


@pytest.mark.parametrize("name", ALTERNATIVES)
def test_params_are_frozen_scalar_param_fields(name):
    cls = FUSIONS.get(name)
    assert dataclasses.is_dataclass(cls.Params) and cls.Params.__dataclass_params__.frozen
    for f in dataclasses.fields(cls.Params):
        assert isinstance(f.default, (float, int, str)), f.name
        assert f.metadata.get("doc"), f"{name}.{f.name} has no doc"


def test_weighted_sum_gain_fields_are_the_four_controllers():
    fields = {f.name for f in dataclasses.fields(FUSIONS.get("weighted_sum").Params)}
    assert fields == {f"gain_{n}" for n in NAMES4}


@pytest.mark.parametrize("name", ALTERNATIVES)
def test_bad_inputs_are_rejected(name):
    s = make(name)
    with pytest.raises(ValueError):
        s.fuse(np.zeros((4, 3)), np.ones(4))
    with pytest.raises(ValueError):
        s.fuse(np.zeros((4, 2)), np.ones(3))
    with pytest.raises(ValueError):
        s.fuse(np.zeros((4, 2)), np.array([1.0, 0.0, 1.0, 1.0]))


@pytest.mark.parametrize("name", ALTERNATIVES)
def test_stateless_and_reset(name):
    s = make(name)
    P = np.array([[0.3, 0.2], [0.25, -0.5], [0.1, 0.8], [0.2, 0.0]])
    R = np.array([0.01, 100.0, 1.0, 10.0])
    first = s.fuse(P, R)
    s.reset()
    assert s.fuse(P, R) == first


# --- shares and order independence (every strategy)

@pytest.mark.parametrize("name", ALTERNATIVES)
@SETTINGS
@given(situations())
def test_shares_are_a_distribution(name, sit):
    P, R = sit
    res = make(name, names_for(len(R))).fuse(P, R)
    for shares in (res.share_v, res.share_w):
        assert len(shares) == len(R)
        assert all(s >= 0.0 for s in shares)
        assert math.isclose(sum(shares), 1.0, rel_tol=1e-9)


@pytest.mark.parametrize("name", ALTERNATIVES)
@SETTINGS
@given(situations(n_min=2), st.randoms(use_true_random=False))
def test_permuting_controllers_permutes_nothing_in_the_output(name, sit, rnd):
    P, R = sit
    # Exact ties make winner-takes-all choices depend on file order by design; keep them out.
    assume(len(set(np.round(np.log10(R), 6))) == len(R))
    assume(len(set(np.round(P[:, 0], 9))) == len(R))
    perm = list(range(len(R)))
    rnd.shuffle(perm)
    names = names_for(len(R))
    a = make(name, names).fuse(P, R)
    b = make(name, tuple(names[i] for i in perm)).fuse(P[perm], R[perm])
    assert b.v == pytest.approx(a.v, abs=1e-12)
    assert b.w == pytest.approx(a.w, abs=1e-12)
    assert np.allclose(np.asarray(b.share_v), np.asarray(a.share_v)[perm], atol=1e-12)
    assert np.allclose(np.asarray(b.share_w), np.asarray(a.share_w)[perm], atol=1e-12)


# --- blend (Saffiotti): C = 1/R is the inverse-variance weighted mean

@SETTINGS
@given(situations())
def test_blend_inverse_R_is_the_inverse_variance_mean(sit):
    P, R = sit
    res = make("blend").fuse(P, R)
    v, w = inverse_variance_mean(P, R)
    assert res.v == pytest.approx(v, rel=1e-12, abs=1e-15)
    assert res.w == pytest.approx(w, rel=1e-12, abs=1e-15)


def test_blend_degree_reads_the_singletons_on_a_log_scale():
    # C(TS, S, M, B) = 1, 0.75, 0.5, 0.25 (TB -> 0); u* = sum C u / sum C = (1*0.3 + .75*0.2 + .5*0.1 + .25*0) / 2.5
    P = np.array([[0.3, 1.0], [0.2, -1.0], [0.1, 0.5], [0.0, 0.0], [0.3, 0.9]])
    R = np.array([SINGLETONS[k] for k in ("TS", "S", "M", "B", "TB")])
    res = make("blend", context="degree").fuse(P, R)
    assert res.v == pytest.approx((0.3 + 0.75 * 0.2 + 0.5 * 0.1) / 2.5)
    assert res.w == pytest.approx((1.0 - 0.75 + 0.25) / 2.5)
    assert res.share_v[4] == 0.0


def test_blend_degree_all_distrusted_falls_back_to_inverse_R():
    P = np.array([[0.3, 1.0], [0.1, -1.0]])
    R = np.array([100.0, 400.0])
    res = make("blend", context="degree").fuse(P, R)
    assert res.v == pytest.approx((0.3 / 100 + 0.1 / 400) / (1 / 100 + 1 / 400))


def test_blend_inverse_std():
    P = np.array([[0.3, 1.0], [0.1, -1.0]])
    R = np.array([0.01, 1.0])  # C = 10, 1
    res = make("blend", context="inverse_std").fuse(P, R)
    assert res.v == pytest.approx((10 * 0.3 + 0.1) / 11)
    assert res.w == pytest.approx((10 - 1) / 11)


def test_blend_degree_bounds_must_be_ordered():
    with pytest.raises(DifnavError, match="r_distrusted > r_trusted"):
        make("blend", context="degree", r_trusted=10.0, r_distrusted=1.0)


def test_blend_equals_dif_in_the_q_to_infinity_limit():
    """The ablation's premise (DESIGN §5, §8): DIF with q -> infinity is blend with C = 1/R."""
    dif = make("dif", q_v=1e12, q_w=1e12)
    P = np.array([[0.3, 0.2], [0.25, -0.5], [0.1, 0.8], [0.2, 0.0]])
    R = np.array([0.01, 100.0, 1.0, 10.0])
    try:
        dif.fuse(P * 0.5, R)  # an earlier cycle the limit must forget
        res = dif.fuse(P, R)
    except NotImplementedError:
        pytest.skip("dif.fuse not implemented yet")
    v, w = inverse_variance_mean(P, R)
    assert res.v == pytest.approx(v, rel=1e-6)
    assert res.w == pytest.approx(w, rel=1e-6)


# --- priority: the least-R controller's proposal, exactly

@SETTINGS
@given(situations())
def test_priority_returns_the_least_R_proposal(sit):
    P, R = sit
    i = min(range(len(R)), key=lambda k: (R[k], k))
    assume(all(R[k] > R[i] * (1 + 1e-6) for k in range(len(R)) if k != i))
    res = make("priority").fuse(P, R)
    assert (res.v, res.w) == (P[i, 0], P[i, 1])
    assert res.share_v[i] == 1.0 and res.share_w[i] == 1.0


def test_priority_ties_go_to_the_first_listed():
    P = np.array([[0.1, 0.1], [0.2, 0.2], [0.3, 0.3]])
    res = make("priority").fuse(P, np.array([1.0, 0.1, 0.1]))
    assert (res.v, res.w) == (0.2, 0.2)


# --- weighted_sum (AuRA): fixed gains, normalised by their sum

@pytest.mark.parametrize("k", range(4))
def test_weighted_sum_one_nonzero_gain_returns_that_proposal(k):
    gains = {f"gain_{n}": (2.5 if i == k else 0.0) for i, n in enumerate(NAMES4)}
    P = np.array([[0.3, 0.2], [0.25, -0.5], [0.1, 0.8], [0.2, 0.0]])
    R = np.array([0.01, 100.0, 1.0, 10.0])  # ignored by design
    res = make("weighted_sum", **gains).fuse(P, R)
    assert (res.v, res.w) == pytest.approx((P[k, 0], P[k, 1]), abs=1e-15)


def test_weighted_sum_hand_computed_and_ignores_R():
    gains = dict(gain_corridor=1.0, gain_point_to_point=2.0, gain_obstacle_avoidance=3.0, gain_wall_following=4.0)
    P = np.array([[0.3, 0.2], [0.25, -0.5], [0.1, 0.8], [0.2, 0.0]])
    s = make("weighted_sum", **gains)
    res = s.fuse(P, np.array([0.01, 100.0, 1.0, 10.0]))
    # (1*0.3 + 2*0.25 + 3*0.1 + 4*0.2) / 10 = 0.19; (0.2 - 1.0 + 2.4 + 0) / 10 = 0.16
    assert (res.v, res.w) == pytest.approx((0.19, 0.16))
    assert res.share_v == pytest.approx((0.1, 0.2, 0.3, 0.4))
    assert s.fuse(P, np.ones(4)) == res


def test_weighted_sum_uses_names_not_positions():
    s = make("weighted_sum", names=("wall_following", "corridor"), gain_corridor=0.0)
    res = s.fuse(np.array([[0.1, 0.5], [0.3, -0.5]]), np.ones(2))
    assert (res.v, res.w) == (0.1, 0.5)


def test_weighted_sum_errors():
    P, R = np.zeros((2, 2)), np.ones(2)
    with pytest.raises(DifnavError, match="no gain for controller 'spiral'"):
        make("weighted_sum", names=("corridor", "spiral")).fuse(P, R)
    with pytest.raises(ValueError, match="names"):
        make("weighted_sum", names=()).fuse(P, R)
    with pytest.raises(DifnavError, match="at least one gain > 0"):
        make("weighted_sum", names=("corridor", "wall_following"), gain_corridor=0.0,
             gain_wall_following=0.0).fuse(P, R)


# --- outputs inside the proposals' convex hull (where the method guarantees it)

@pytest.mark.parametrize("name", ("weighted_sum", "blend", "priority"))
@SETTINGS
@given(situations())
def test_convex_methods_stay_in_the_hull(name, sit):
    P, R = sit
    res = make(name, names_for(len(R))).fuse(P, R)
    assert in_hull((res.v, res.w), P)


# --- DAMN: votes over turn commands, least trusted speed

W_STEP = 2 * ROBOT.w_max / 40  # default 41 cells over +-w_max


def least_trusted_speed(P, R, trust_max=1.0):
    """Least v among R <= trust_max; if none, among the least-R controllers (all of them on a tie)."""
    trusted = R <= trust_max
    if not trusted.any():
        trusted = R == R.min()
    return P[trusted, 0].min()


@SETTINGS
@given(st.floats(-1.0, 1.0), st.lists(st.tuples(st.floats(0.0, 0.3), st.floats(-2.0, 2.0)), min_size=1, max_size=4))
def test_damn_same_turn_rate_is_picked_with_the_least_speed(w0, rows):
    P = np.array([[v, w0] for v, _ in rows])
    R = 10.0 ** np.array([r for _, r in rows])
    res = make("damn").fuse(P, R)
    assert abs(res.w - w0) <= W_STEP / 2 + 1e-12  # the nearest cell
    assert res.v == least_trusted_speed(P, R)


@SETTINGS
@given(st.floats(-3.0, 3.0), st.lists(st.tuples(st.floats(0.05, 0.3), st.floats(-2.0, 2.0)), min_size=1, max_size=4))
def test_damn_curvature_same_curvature_is_picked(kappa, rows):
    # all controllers on the arc of curvature kappa: w_i = kappa v_i (v_i >= v_floor)
    P = np.array([[v, kappa * v] for v, _ in rows])
    R = 10.0 ** np.array([r for _, r in rows])
    s = make("damn", vote_space="curvature")
    res = s.fuse(P, R)
    k_step = 2 * 10.0 / 40  # curvature_max 10 1/m, 41 cells
    assert abs(res.extra["command_voted"] - kappa) <= k_step / 2 + 1e-9
    v_least = least_trusted_speed(P, R)
    assert res.v == v_least
    assert res.w == pytest.approx(np.clip(res.extra["command_voted"] * max(v_least, 0.05), -1, 1))


def test_damn_untrusted_speed_is_ignored():
    P = np.array([[0.3, 0.0], [0.05, 0.0], [0.2, 0.0]])
    R = np.array([0.01, 100.0, 1.0])  # trusted: 0 and 2
    res = make("damn").fuse(P, R)
    assert res.v == 0.2 and res.share_v == (0.0, 0.0, 1.0)


def test_damn_turns_in_place_when_asked():
    # turn_rate votes keep w when the least speed is 0 (obstacle ahead)
    res = make("damn").fuse(np.array([[0.0, 0.8], [0.3, 0.8]]), np.array([0.01, 0.1]))
    assert res.v == 0.0 and res.w == pytest.approx(0.8)


@SETTINGS
@given(situations())
def test_damn_turn_within_one_cell_of_the_proposals(sit):
    P, R = sit
    res = make("damn").fuse(P, R)
    assert P[:, 1].min() - W_STEP - 1e-12 <= res.w <= P[:, 1].max() + W_STEP + 1e-12
    assert res.v in set(P[:, 0])


def test_damn_weight_decides_between_two_turns():
    # one strongly trusted controller left, one weak one right, far apart: the strong one's cell wins
    res = make("damn").fuse(np.array([[0.3, 0.6], [0.3, -0.6]]), np.array([0.01, 1.0]))
    assert res.w == pytest.approx(0.6)


# --- MOBC: grid of (v, w) actions, satisficing set

V_AXIS = np.linspace(0.0, ROBOT.v_max, 21)
W_AXIS = np.linspace(-ROBOT.w_max, ROBOT.w_max, 41)


@SETTINGS
@given(st.floats(-0.1, 0.4), st.floats(-1.2, 1.2), st.floats(-2.0, 2.0))
def test_mobc_one_controller_picks_the_nearest_grid_action(v0, w0, log_r):
    res = make("mobc").fuse(np.array([[v0, w0]]), np.array([10.0 ** log_r]))
    dv = np.abs(V_AXIS - v0)
    dw = np.abs(W_AXIS - w0)
    assert abs(res.v - v0) <= dv.min() + 1e-12
    assert abs(res.w - w0) <= dw.min() + 1e-12
    assert res.v in set(V_AXIS) and res.w in set(W_AXIS)


def test_mobc_satisficing_set_overrules_the_weighted_argmax():
    # A (weight 100) asks w = +1, B (weight 1) asks w = -1, both trusted, same v = 0.3 (on the grid).
    # width 0.5: score >= 0.1 <=> |w - w_i| <= 0.5 sqrt(2 ln 10) = 1.073, so satisficing w in [-0.073, 0.073];
    # A's weight pulls the choice to the largest grid w there: 0.05.
    P = np.array([[0.3, 1.0], [0.3, -1.0]])
    res = make("mobc", width=0.5).fuse(P, np.array([0.01, 1.0]))
    assert (res.v, res.w) == pytest.approx((0.3, 0.05))
    assert not res.extra["fallback"]


def test_mobc_empty_satisficing_set_falls_back_to_weighted_argmax():
    # width 0.25: the two need |w - w_i| <= 0.537 from both ends 2 apart -> empty; A's proposal wins
    P = np.array([[0.3, 1.0], [0.3, -1.0]])
    res = make("mobc", width=0.25).fuse(P, np.array([0.01, 1.0]))
    assert (res.v, res.w) == pytest.approx((0.3, 1.0))
    assert res.extra["fallback"]


def test_mobc_untrusted_controller_does_not_constrain():
    # B is untrusted (R = 100 > trust_max): no satisficing constraint from it, A's proposal wins
    P = np.array([[0.3, 1.0], [0.3, -1.0]])
    res = make("mobc", width=0.5).fuse(P, np.array([0.01, 100.0]))
    assert (res.v, res.w) == pytest.approx((0.3, 1.0))
