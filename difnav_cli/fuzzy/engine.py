"""Zero-order Takagi-Sugeno pieces: conjunctions and the fuzzy mean (DESIGN §4, the paper's eq. 1).

A rule "IF x1 is A AND x2 is B THEN y is b" fires with strength beta = T(mu_A(x1), mu_B(x2)), T the
conjunction (``product``, the default, or ``min``); the output is the fuzzy mean
    y = sum_i beta_i b_i / sum_i beta_i.
Conjunctions are registered (``CONJUNCTIONS``) under the name the YAML's ``conjunction:`` uses; each
entry is a pair (scalar function, numpy ufunc-like function).
"""

from __future__ import annotations

from typing import Callable, Iterable

import numpy as np

from difnav_cli.registry import Registry

Conjunction = tuple[Callable[[float, float], float], Callable[[np.ndarray, np.ndarray], np.ndarray]]

CONJUNCTIONS: Registry[Conjunction] = Registry("conjunction")
CONJUNCTIONS.register("product")((lambda a, b: a * b, np.multiply))
CONJUNCTIONS.register("min")((lambda a, b: a if a < b else b, np.minimum))


def fuzzy_mean(strengths: Iterable[float], values: Iterable[float]) -> float:
    """y = sum(beta_i b_i) / sum(beta_i); ZeroDivisionError when no rule fires."""
    num = den = 0.0
    for beta, b in zip(strengths, values):
        num += beta * b
        den += beta
    if den <= 0.0:
        raise ZeroDivisionError("no rule fired: the fuzzy mean is undefined")
    return num / den
