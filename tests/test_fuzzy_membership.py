"""Membership shapes: hand values, open shoulders, registry, and scalar == array invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from difnav_cli.fuzzy.engine import CONJUNCTIONS, fuzzy_mean
from difnav_cli.fuzzy.membership import SHAPES, Trapezoid, Triangle, make_shape
from difnav_cli.registry import UnknownName

INF = math.inf


@pytest.mark.parametrize("x, mu", [(-0.1, 0.0), (0.3, 0.0), (0.45, 0.5), (0.6, 1.0), (0.8, 0.5), (1.0, 0.0), (2.0, 0.0)])
def test_triangle_hand_values(x, mu):
    assert Triangle((0.3, 0.6, 1.0)).mu(x) == pytest.approx(mu, abs=1e-15)


@pytest.mark.parametrize("x, mu", [(-0.01, 0.0), (0.0, 1.0), (0.3, 1.0), (0.45, 0.5), (0.6, 0.0)])
def test_trapezoid_with_vertical_left_flank(x, mu):
    # DESIGN §4's TS (0, 0, 0.3, 0.6): 1 from 0 (included) to 0.3
    assert Trapezoid((0.0, 0.0, 0.3, 0.6)).mu(x) == pytest.approx(mu, abs=1e-15)


@pytest.mark.parametrize("x, mu", [(1.5, 0.0), (1.85, 0.5), (2.2, 1.0), (5.0, 1.0), (1e300, 1.0), (INF, 1.0)])
def test_open_right_shoulder(x, mu):
    # DESIGN §4's TB (1.5, 2.2, inf), written [1.5, 2.2, .inf, .inf]
    assert Trapezoid((1.5, 2.2, INF, INF)).mu(x) == pytest.approx(mu, abs=1e-15)


def test_open_left_shoulder():
    t = Trapezoid((-INF, -INF, 1.0, 2.0))
    assert t.mu(-1e9) == 1.0 and t.mu(1.5) == 0.5 and t.mu(2.0) == 0.0


def test_nan_has_no_membership():
    for sh in (Triangle((0, 1, 2)), Trapezoid((0, 0, 1, 2)), Trapezoid((1, 2, INF, INF))):
        assert sh.mu(math.nan) == 0.0
        assert sh.mu_array(np.array([math.nan]))[0] == 0.0


@pytest.mark.parametrize("points", [(1, 0, 2), (0, INF, 2), (math.nan, 1, 2), (0, 1)])
def test_bad_triangles_are_rejected(points):
    assert Triangle.validate(points) is not None
    with pytest.raises(ValueError):
        Triangle(points)


@pytest.mark.parametrize("points", [(0, 1, 2, INF), (-INF, 0, 1, 2), (0, 1, 3, 2)])
def test_bad_trapezoids_are_rejected(points):
    # an open shoulder must be written c = d = .inf (or a = b = -.inf)
    assert Trapezoid.validate(points) is not None


def test_registry():
    assert {"triangle", "trapezoid"} <= set(SHAPES.names())
    assert make_shape("triangle", [0, 1, 2]).mu(0.5) == 0.5
    with pytest.raises(UnknownName) as e:
        make_shape("triangel", [0, 1, 2])
    assert "did you mean 'triangle'?" in str(e.value)
    with pytest.raises(ValueError):
        SHAPES.register("triangle")(Triangle)


def test_conjunctions_and_fuzzy_mean():
    prod, _ = CONJUNCTIONS.get("product")
    mn, _ = CONJUNCTIONS.get("min")
    assert prod(0.5, 0.4) == pytest.approx(0.2) and mn(0.5, 0.4) == 0.4
    # (0.25 * 100 + 0.75 * 10) / 1 = 32.5
    assert fuzzy_mean([0.25, 0.75], [100.0, 10.0]) == pytest.approx(32.5)
    with pytest.raises(ZeroDivisionError):
        fuzzy_mean([0.0], [1.0])


finite = st.floats(min_value=-10, max_value=10, allow_nan=False)


@st.composite
def shapes(draw):
    pts = sorted(draw(st.lists(finite, min_size=4, max_size=4)))
    kind = draw(st.sampled_from(["triangle", "trapezoid", "shoulder"]))
    if kind == "triangle":
        return Triangle(pts[:3])
    if kind == "shoulder":
        return Trapezoid((pts[0], pts[1], INF, INF))
    return Trapezoid(pts)


@settings(max_examples=150, deadline=None)
@given(shapes(), st.lists(st.floats(min_value=-20, max_value=20, allow_nan=False), min_size=1, max_size=20))
def test_membership_in_unit_interval_and_array_equals_scalar(shape, xs):
    arr = shape.mu_array(np.array(xs))
    for x, m in zip(xs, arr):
        s = shape.mu(x)
        assert 0.0 <= s <= 1.0
        assert m == s  # same branches, same arithmetic: exactly equal


@settings(max_examples=100, deadline=None)
@given(shapes())
def test_membership_is_one_on_the_plateau(shape):
    pts = shape.as_trapezoid()
    assert pts is not None
    a, b, c, d = pts
    assert shape.mu(b) == 1.0
    if math.isfinite(c):
        assert shape.mu(c) == 1.0
