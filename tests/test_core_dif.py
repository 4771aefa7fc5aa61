"""The decentralised information filter (DESIGN §5) against closed forms and independent references.

References written here: a centralised information filter fed all observations at once (matrix
form, H a column of ones, R diagonal) and a covariance-form Kalman filter.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import difnav_cli.fusion  # noqa: F401  (registers)
from difnav_cli.fusion.base import FUSIONS, FusionResult
from difnav_cli.fusion.dif import DIF, DIFParams, steady_pole
from difnav_cli.params import RobotParams

ROBOT = RobotParams()  # v_max 0.3, w_max 1.0
SV, SW = ROBOT.v_max ** 2, ROBOT.w_max ** 2
SINGLETONS = (0.01, 0.1, 1.0, 10.0, 100.0)
SETTINGS = settings(max_examples=60, deadline=None)

r_values = st.floats(0.01, 100.0) | st.sampled_from(SINGLETONS)


@st.composite
def sequences(draw, n_min=1, n_max=6, steps_max=25):
    n = draw(st.integers(n_min, n_max))
    steps = draw(st.integers(1, steps_max))
    seq = []
    for _ in range(steps):
        props = [(draw(st.floats(-0.3, 0.3)), draw(st.floats(-1.0, 1.0))) for _ in range(n)]
        R = [draw(r_values) for _ in range(n)]
        seq.append((props, R))
    return seq


def make(q_v=0.02, q_w=0.02, prior=1e-6, n=4):
    dif = FUSIONS.get("dif")(DIFParams(q_v=q_v, q_w=q_w, prior_information=prior), ROBOT)
    dif.names = tuple(f"c{i}" for i in range(n))
    return dif


class CentralisedIF:
    """One information filter that takes the whole observation vector z = H x + noise, H = 1 (n x 1)."""

    def __init__(self, q, Y0):
        self.q, self.Y = q, np.array([[Y0]])
        self.x = np.zeros((1, 1))

    def step(self, z, R):
        n = len(z)
        H = np.ones((n, 1))
        Rinv = np.diag(1.0 / np.asarray(R, dtype=float))
        Yp = np.linalg.inv(np.linalg.inv(self.Y) + self.q)
        yp = Yp @ self.x
        Y = Yp + H.T @ Rinv @ H
        y = yp + H.T @ Rinv @ np.asarray(z, dtype=float).reshape(n, 1)
        self.Y = Y
        self.x = np.linalg.solve(Y, y)
        return float(self.x[0, 0]), float(Yp[0, 0]), float(Y[0, 0])


class CovarianceKF:
    """Covariance-form Kalman filter, random walk, vector observation H = 1."""

    def __init__(self, q, P0):
        self.q, self.P, self.x = q, np.array([[P0]]), np.zeros((1, 1))

    def step(self, z, R):
        n = len(z)
        H = np.ones((n, 1))
        Pp = self.P + self.q
        S = H @ Pp @ H.T + np.diag(np.asarray(R, dtype=float))
        K = Pp @ H.T @ np.linalg.inv(S)
        self.x = self.x + K @ (np.asarray(z, dtype=float).reshape(n, 1) - H @ self.x)
        self.P = (np.eye(1) - K @ H) @ Pp
        return float(self.x[0, 0])


def test_registered_and_result_type():
    assert FUSIONS.get("dif") is DIF
    res = make().fuse(((0.2, 0.1), (0.1, -0.1), (0.0, 0.0), (0.3, 0.5)), (0.01, 100.0, 100.0, 1.0))
    assert isinstance(res, FusionResult)
    assert set(res.extra) == {"v", "w"} and set(res.extra["v"]) == {"Y_prior", "Y"}


@SETTINGS
@given(seq=sequences(), q=st.floats(1e-3, 10.0))
def test_equals_centralised_information_filter(seq, q):
    dif = make(q_v=q, q_w=q, n=len(seq[0][1]))
    refs = {"v": CentralisedIF(q * SV, 1e-6 / SV), "w": CentralisedIF(q * SW, 1e-6 / SW)}
    for props, R in seq:
        res = dif.fuse(props, R)
        for ch, k, s, u in (("v", 0, SV, res.v), ("w", 1, SW, res.w)):
            x, Yp, Y = refs[ch].step([p[k] for p in props], [r * s for r in R])
            assert u == pytest.approx(x, rel=1e-12, abs=1e-12)
            assert res.extra[ch]["Y_prior"] == pytest.approx(Yp, rel=1e-12)
            assert res.extra[ch]["Y"] == pytest.approx(Y, rel=1e-12)


@SETTINGS
@given(seq=sequences(steps_max=10), q=st.floats(1e-2, 10.0))
def test_agrees_with_covariance_form_kalman_filter(seq, q):
    # a moderate prior (Y0 = 1): the covariance form loses digits to cancellation with P0 ~ 1e5
    dif = make(q_v=q, q_w=q, prior=1.0, n=len(seq[0][1]))
    kf = CovarianceKF(q * SV, SV / 1.0)
    for props, R in seq:
        res = dif.fuse(props, R)
        assert res.v == pytest.approx(kf.step([p[0] for p in props], [r * SV for r in R]), rel=1e-8, abs=1e-10)


@SETTINGS
@given(seq=sequences(steps_max=8))
def test_huge_q_gives_inverse_variance_weighted_mean(seq):
    dif = make(q_v=1e12, q_w=1e12, n=len(seq[0][1]))
    for props, R in seq:
        res = dif.fuse(props, R)
        S = sum(1.0 / r for r in R)
        assert res.v == pytest.approx(sum(p[0] / r for p, r in zip(props, R)) / S, abs=1e-9)
        assert res.w == pytest.approx(sum(p[1] / r for p, r in zip(props, R)) / S, abs=1e-9)
        assert res.prior_share_v < 1e-9


@SETTINGS
@given(seq=sequences(steps_max=12), c=st.floats(1e-3, 1e3), q=st.floats(1e-3, 10.0))
def test_scaling_every_R_and_q_together_changes_nothing(seq, c, q):
    # information scales as 1/variance, so the prior information scales by 1/c
    a = make(q_v=q, q_w=q, prior=1e-6, n=len(seq[0][1]))
    b = make(q_v=q * c, q_w=q * c, prior=1e-6 / c, n=len(seq[0][1]))
    for props, R in seq:
        ra, rb = a.fuse(props, R), b.fuse(props, [r * c for r in R])
        assert rb.v == pytest.approx(ra.v, rel=1e-12, abs=1e-13)
        assert rb.w == pytest.approx(ra.w, rel=1e-12, abs=1e-13)
        assert rb.share_w == pytest.approx(ra.share_w, rel=1e-12, abs=1e-15)


@SETTINGS
@given(seq=sequences())
def test_convex_combination_of_previous_output_and_proposals(seq):
    dif = make(n=len(seq[0][1]))
    prev_v = prev_w = 0.0
    for props, R in seq:
        res = dif.fuse(props, R)
        for k, u, prev, shares, prior in ((0, res.v, prev_v, res.share_v, res.prior_share_v),
                                           (1, res.w, prev_w, res.share_w, res.prior_share_w)):
            assert all(s >= 0.0 for s in shares) and prior >= 0.0
            assert sum(shares) + prior == pytest.approx(1.0, abs=1e-12)
            assert u == pytest.approx(prior * prev + sum(s * p[k] for s, p in zip(shares, props)), abs=1e-12)
            lo = min([prev] + [p[k] for p in props])
            hi = max([prev] + [p[k] for p in props])
            assert lo - 1e-12 <= u <= hi + 1e-12
        # the share is each controller's information over the total: proportional to 1/R
        for s, r in zip(res.share_v, R):
            assert s * r == pytest.approx(res.share_v[0] * R[0], rel=1e-9)
        prev_v, prev_w = res.v, res.w


@SETTINGS
@given(seq=sequences(n_min=2), data=st.data())
def test_order_of_the_controllers_does_not_matter(seq, data):
    n = len(seq[0][1])
    perm = data.draw(st.permutations(range(n)))
    a, b = make(n=n), make(n=n)
    for props, R in seq:
        ra = a.fuse(props, R)
        rb = b.fuse([props[i] for i in perm], [R[i] for i in perm])
        assert rb.v == pytest.approx(ra.v, rel=1e-12, abs=1e-13)
        assert rb.w == pytest.approx(ra.w, rel=1e-12, abs=1e-13)
        assert rb.share_v == pytest.approx([ra.share_v[i] for i in perm], abs=1e-13)


@SETTINGS
@given(R=st.lists(r_values, min_size=1, max_size=4), q=st.floats(1e-3, 10.0),
       z=st.lists(st.floats(-0.3, 0.3), min_size=4, max_size=4))
def test_constant_inputs_converge_with_the_closed_form_pole(R, q, z):
    n = len(R)
    props = [(z[i], 0.0) for i in range(n)]
    S = sum(1.0 / r for r in R)  # dimensionless: the channel's scaling cancels in q*S
    a = (S / 2.0) * (math.sqrt(1.0 + 4.0 / (q * S)) - 1.0)
    pole = a / (a + S)
    mean = sum(zi / r for zi, r in zip(z, R)) / S
    dif = make(q_v=q, n=n)
    # Y converges geometrically at rate pole^2: run long enough for ~1e-14
    steps = 50 + int(math.log(1e-14) / math.log(pole * pole))
    for _ in range(steps):
        res = dif.fuse(props, R)
    # x(k+1) - mean = (Y-/Y) (x(k) - mean): the prior's share is the pole once Y has converged
    assert res.prior_share_v == pytest.approx(pole, rel=1e-9)
    assert res.extra["v"]["Y_prior"] == pytest.approx(a / SV, rel=1e-9)
    assert res.v == pytest.approx(mean, abs=1e-9)
    assert steady_pole(q, S) == pytest.approx(pole, rel=1e-12)


def test_lag_of_constant_inputs_step_by_step():
    # one controller TS (0.01), three TB (100): q S ~ 2, pole ~ 0.27 (DESIGN §5 default)
    R = (0.01, 100.0, 100.0, 100.0)
    props = ((0.3, 0.5),) + ((0.0, 0.0),) * 3
    S = sum(1.0 / r for r in R)
    q = 0.02
    a = (S / 2.0) * (math.sqrt(1.0 + 4.0 / (q * S)) - 1.0)
    pole = a / (a + S)
    assert 0.26 < pole < 0.28
    mean_w = 0.5 * (1.0 / 0.01) / S
    dif = make(q_v=q, q_w=q)
    # first let Y converge (rate pole^2 ~ 0.07 per step) on zero inputs, then step the inputs:
    # the error then shrinks by exactly the pole every sample, starting from mean_w
    for _ in range(30):
        dif.fuse(((0.0, 0.0),) * 4, R)
    errs = [dif.fuse(props, R).w - mean_w for _ in range(8)]
    assert errs[0] == pytest.approx(-pole * mean_w, rel=1e-9)
    for e0, e1 in zip(errs, errs[1:]):
        assert e1 / e0 == pytest.approx(pole, rel=1e-6)


def test_steady_pole_is_the_riccati_fixed_point():
    for q, S in ((0.02, 100.03), (0.02, 0.04), (1.0, 3.0)):
        p = steady_pole(q, S)
        a = S * p / (1.0 - p)
        assert a == pytest.approx(1.0 / (1.0 / (a + S) + q), rel=1e-12)


def test_reset_returns_to_the_prior():
    dif = make()
    props, R = ((0.3, 1.0),) * 4, (1.0,) * 4
    first = dif.fuse(props, R)
    for _ in range(5):
        dif.fuse(((0.0, 0.0),) * 4, R)
    dif.reset()
    again = dif.fuse(props, R)
    assert (again.v, again.w, again.extra) == (first.v, first.w, first.extra)


def test_bad_inputs_raise_clear_errors():
    dif = make()
    with pytest.raises(ValueError, match="expected covariances > 0"):
        dif.fuse(((0.1, 0.1),) * 4, (1.0, 0.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="expected covariances > 0"):
        dif.fuse(((0.1, 0.1),) * 4, (1.0, 1.0, math.inf, 1.0))
    with pytest.raises(ValueError, match="one proposal per covariance"):
        dif.fuse(((0.1, 0.1),) * 3, (1.0,) * 4)
    with pytest.raises(ValueError, match="non-finite"):
        dif.fuse(((math.nan, 0.1),) + ((0.1, 0.1),) * 3, (1.0,) * 4)


def test_accepts_numpy_inputs():
    dif = make()
    res = dif.fuse(np.array([[0.3, 0.1], [0.1, 0.1], [0.2, -0.2], [0.0, 0.0]]), np.array([1.0, 1.0, 1.0, 1.0]))
    assert res.v == pytest.approx(0.15, rel=1e-5)  # prior information 1e-6 barely weighs
