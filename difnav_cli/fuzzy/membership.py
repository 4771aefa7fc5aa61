"""Membership-function shapes, registered under the name the YAML uses (``shape: triangle``).

A shape is a small class built from its breakpoints (``points``, in the input's unit: m or m^2):

- ``triangle`` (a, b, c), a <= b <= c: 0 outside (a, c), 1 at b, linear in between.
- ``trapezoid`` (a, b, c, d), a <= b <= c <= d: 0 outside (a, d), 1 on [b, c], linear on the flanks.
  Open shoulders are written with YAML's infinity: ``c = d = .inf`` keeps the value 1 for every
  x >= b, e.g. DESIGN §4's TB (1.5, 2.2, inf) is ``[1.5, 2.2, .inf, .inf]``; ``a = b = -.inf`` likewise
  to the left. No other breakpoint may be infinite. A vertical flank (a == b or c == d) is
  allowed: the plateau then includes that end, e.g. TS (0, 0, 0.3, 0.6) is 1 at x = 0.

Every shape offers ``mu(x)`` (float), ``mu_array(x)`` (numpy), ``breakpoints()`` and
``as_trapezoid()``: (a, b, c, d) when the shape is a trapezoid in disguise (triangles are: b == c),
else None. ``validate(points)`` returns a message for bad breakpoints.
To add a shape: subclass ``Shape``, set ``n_points``, implement the methods, decorate with
``@SHAPES.register("name")``.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from difnav_cli.registry import Registry


class Shape:
    """Base of the membership shapes. ``points`` are the breakpoints in the input's unit."""

    n_points: ClassVar[int]
    #: which breakpoints may be infinite (open shoulders): indices -> the sign they must have
    infinite_ok: ClassVar[dict[int, float]] = {}

    def __init__(self, points: tuple[float, ...] | list[float]):
        msg = self.validate(points)
        if msg is not None:
            raise ValueError(msg)
        self.points = tuple(float(p) for p in points)

    @classmethod
    def validate(cls, points) -> str | None:
        """A message if ``points`` are not ``n_points`` ordered numbers, finite except open shoulders."""
        if len(points) != cls.n_points:
            return f"expected {cls.n_points} breakpoints, but got {len(points)}"
        for i, p in enumerate(points):
            if math.isnan(p) or (math.isinf(p) and cls.infinite_ok.get(i) != math.copysign(1.0, p)):
                return f"breakpoint {i + 1} must be finite, but got {p}"
        if any(b < a for a, b in zip(points, points[1:])):
            return f"breakpoints must be in non-decreasing order, but got {list(points)}"
        return None

    def mu(self, x: float) -> float:
        raise NotImplementedError

    def mu_array(self, x: np.ndarray) -> np.ndarray:
        return np.vectorize(self.mu, otypes=[float])(x)

    def breakpoints(self) -> tuple[float, ...]:
        """Points between which the function is linear (for exact coverage checks)."""
        return tuple(p for p in self.points if math.isfinite(p))

    def as_trapezoid(self) -> tuple[float, float, float, float] | None:
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}{self.points}"


SHAPES: Registry[type[Shape]] = Registry("membership shape")


def trapezoid_mu(x: float, a: float, b: float, c: float, d: float) -> float:
    """Trapezoid (a, b, c, d) at x; vertical flanks and infinite shoulders allowed; NaN gives 0."""
    if b <= x <= c:
        return 1.0
    if a < x < b:
        return (x - a) / (b - a)
    if c < x < d:
        return (d - x) / (d - c)
    return 0.0


@SHAPES.register("trapezoid")
class Trapezoid(Shape):
    """Trapezoid (a, b, c, d): 1 on [b, c]; ``a = b = -.inf`` or ``c = d = .inf`` for open shoulders."""

    n_points = 4
    infinite_ok = {0: -1.0, 1: -1.0, 2: 1.0, 3: 1.0}

    @classmethod
    def validate(cls, points) -> str | None:
        msg = super().validate(points)
        if msg is None and math.isinf(points[0]) != math.isinf(points[1]):
            return f"an open left shoulder is written a = b = -.inf, but got {list(points)}"
        if msg is None and math.isinf(points[2]) != math.isinf(points[3]):
            return f"an open right shoulder is written c = d = .inf, but got {list(points)}"
        return msg

    def mu(self, x: float) -> float:
        a, b, c, d = self.points
        return trapezoid_mu(x, a, b, c, d)

    def mu_array(self, x: np.ndarray) -> np.ndarray:
        return trapezoid_array(np.asarray(x, dtype=float), *self.points)

    def as_trapezoid(self):
        return self.points  # type: ignore[return-value]


@SHAPES.register("triangle")
class Triangle(Shape):
    """Triangle (a, b, c): 1 at b, 0 outside (a, c)."""

    n_points = 3

    def mu(self, x: float) -> float:
        a, b, c = self.points
        return trapezoid_mu(x, a, b, b, c)

    def mu_array(self, x: np.ndarray) -> np.ndarray:
        a, b, c = self.points
        return trapezoid_array(np.asarray(x, dtype=float), a, b, b, c)

    def as_trapezoid(self):
        a, b, c = self.points
        return (a, b, b, c)


def trapezoid_array(x: np.ndarray, a: float, b: float, c: float, d: float) -> np.ndarray:
    """Vectorised ``trapezoid_mu``: min(rising ramp, falling ramp) clipped to [0, 1]; NaN gives 0.

    Inside a flank the ramp is the same expression as the scalar branch, so both paths agree exactly.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        rise = (x - a) / (b - a) if b > a else np.where(x >= b, 1.0, 0.0)
        fall = (d - x) / (d - c) if d > c else np.where(x <= c, 1.0, 0.0)
        mu = np.minimum(rise, fall)
    np.clip(mu, 0.0, 1.0, out=mu)
    mu[np.isnan(mu)] = 0.0
    return mu


def make_shape(name: str, points) -> Shape:
    """Build a registered shape by name (UnknownName / ValueError on bad input)."""
    return SHAPES.get(name)(points)
