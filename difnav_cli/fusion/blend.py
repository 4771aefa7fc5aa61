"""Context-dependent blending (Saffiotti, Konolige & Ruspini 1995), DESIGN §8.

Reference: A. Saffiotti, K. Konolige, E. H. Ruspini, "A multivalued logic approach to integrating planning
and control", Artificial Intelligence 76 (1995) 481-526.

Each behaviour i is active to the degree C_i in [0, inf) to which its context holds; the command is the
context-weighted mean

    u* = sum_i C_i u_i / sum_i C_i          (both channels, the same weights)

In the paper's architecture the contexts come from the same antecedents as the fuzzy supervisor, whose
output is R_i, so the context degrees are read off R_i (``context``):

- ``inverse_R`` (default): C_i = 1/R_i. This is the DIF of DESIGN §5 with q -> infinity (no memory), i.e.
  the inverse-variance weighted mean; ``dif`` vs ``blend`` isolates what the filter's memory adds.
  The same weights serve v and w because scaling every R_i by v_max^2 (or w_max^2) cancels in the ratio.
- ``inverse_std``: C_i = 1/sqrt(R_i), a softer blend (the singletons TS..TB span 1e4 in R, 1e2 here).
- ``degree``: a fuzzy truth value in [0, 1] on the singletons' log scale,
  C_i = clip(log(r_distrusted / R_i) / log(r_distrusted / r_trusted), 0, 1): TS -> 1, S -> 0.75, M -> 0.5,
  B -> 0.25, TB -> 0 with the defaults. When every C_i is 0 (all distrusted) it falls back to 1/R_i.

Stateless; the output is a convex combination of the proposals, so it lies in their convex hull.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from difnav_cli.config.fields import param
from difnav_cli.errors import DifnavError
from difnav_cli.fusion.base import FUSIONS, FusionResult, FusionStrategy


def checked_inputs(proposals, R) -> tuple[np.ndarray, np.ndarray]:
    """Return ``proposals`` as an (n, 2) float array and ``R`` as (n,), checking shapes and R > 0.

    Raises ValueError (a programming error, not a user one: R comes from the supervisor).
    """
    P = np.asarray(proposals, dtype=float)
    r = np.asarray(R, dtype=float).reshape(-1)
    if P.ndim != 2 or P.shape[1] != 2 or P.shape[0] == 0:
        raise ValueError(f"expected proposals of shape (n, 2) with n >= 1, but got {P.shape}")
    if r.shape[0] != P.shape[0]:
        raise ValueError(f"expected {P.shape[0]} covariances, but got {r.shape[0]}")
    if not (np.all(np.isfinite(r)) and np.all(r > 0.0)):
        raise ValueError(f"expected finite covariances > 0, but got {r.tolist()}")
    if not np.all(np.isfinite(P)):
        raise ValueError(f"expected finite proposals, but got {P.tolist()}")
    return P, r


def context_degrees(R: np.ndarray, context: str, r_trusted: float, r_distrusted: float) -> np.ndarray:
    """Context degrees C_i (1) from unscaled covariances R_i, per ``context`` (see the module docstring)."""
    if context == "inverse_R":
        return 1.0 / R
    if context == "inverse_std":
        return 1.0 / np.sqrt(R)
    if context == "degree":
        C = np.clip(np.log(r_distrusted / R) / math.log(r_distrusted / r_trusted), 0.0, 1.0)
        # All distrusted: no context holds, yet a command is due; the least-R behaviours lead.
        return C if np.any(C > 0.0) else 1.0 / R
    raise ValueError(f"expected context inverse_R, inverse_std or degree, but got {context!r}")


@dataclass(frozen=True)
class BlendParams:
    context: str = param("inverse_R", choices=("inverse_R", "inverse_std", "degree"),
                         doc="context degree C_i from R_i: inverse_R = 1/R_i (the DIF's q -> infinity limit), "
                             "inverse_std = 1/sqrt(R_i), degree = log-scale truth value in [0, 1]")
    r_trusted: float = param(0.01, unit="1", gt=0.0,
                             doc="for context 'degree': R at or below which C = 1 (the TS singleton)")
    r_distrusted: float = param(100.0, unit="1", gt=0.0,
                                doc="for context 'degree': R at or above which C = 0 (the TB singleton); > r_trusted")


@FUSIONS.register("blend")
class Blend(FusionStrategy):
    """u* = sum(C_i u_i) / sum(C_i) with context degrees C_i from R_i (Saffiotti et al. 1995)."""

    Params = BlendParams

    def __init__(self, params: BlendParams, robot):
        super().__init__(params, robot)
        if params.context == "degree" and not params.r_distrusted > params.r_trusted:
            raise DifnavError(f"blend: expected r_distrusted > r_trusted, but got "
                              f"{params.r_distrusted:g} <= {params.r_trusted:g}", exit_code=1)

    def fuse(self, proposals: np.ndarray, R: np.ndarray) -> FusionResult:
        P, r = checked_inputs(proposals, R)
        p = self.params
        C = context_degrees(r, p.context, p.r_trusted, p.r_distrusted)
        share = C / C.sum()
        # u* = sum_i C_i u_i / sum_i C_i
        v, w = (share @ P).tolist()
        shares = tuple(share.tolist())
        return FusionResult(v=v, w=w, share_v=shares, share_w=shares, extra={"context": C.tolist()})
