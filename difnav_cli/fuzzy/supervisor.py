"""The fuzzy supervisor: one covariance R_i per controller from three sonar features (SPEC §4).

    Supervisor(fuzzy: FuzzySpec)
      .names                                  controller names, output order (table order)
      .covariances(d_min, side_product, side_min) -> tuple[float, ...]     scalar path
      .covariances_batch(d_min, side_product, side_min) -> ndarray (n, len(names))
      .explain(d_min, side_product, side_min) -> [{table, row, column, strength}, ...]

Inputs: d_min and side_min in m, side_product in m^2. Outputs: unscaled, dimensionless R (the
singletons' unit); the filters scale them by v_max^2 / w_max^2.

For each table and each situation, rule (r, c) fires with beta_rc = T(mu_r(rows input), mu_c(columns
input)) and each of the table's controllers gets R_k = sum beta_rc b_rck / sum beta_rc (fuzzy mean).
When no rule of a table fires (an input outside every set: NaN, or outside a linted universe) the
table's controllers get the largest singleton: fully distrusted, never a division by zero.

The scalar path runs every control cycle, so it is precompiled into plain tuples of floats, walks
only the sets with membership > 0 and uses no numpy; the batch path evaluates whole arrays with numpy.
Both evaluate the same formulas and agree to rounding.
"""

from __future__ import annotations

import math

import numpy as np

from difnav_cli.fuzzy.engine import CONJUNCTIONS
from difnav_cli.fuzzy.spec import FuzzySpec

#: The supervisor's three antecedents, in the argument order of ``covariances``.
INPUTS = ("d_min", "side_product", "side_min")


class Supervisor:
    """Zero-order Takagi-Sugeno supervisor compiled from a validated ``FuzzySpec``."""

    def __init__(self, fuzzy: FuzzySpec):
        self.fuzzy = fuzzy
        self.names: tuple[str, ...] = fuzzy.outputs
        values = fuzzy.singleton_values
        self._fallback = max(values.values())
        self._product = fuzzy.conjunction == "product"
        self._conj_scalar, self._conj_array = CONJUNCTIONS.get(fuzzy.conjunction)
        self._shapes = []  # per input: list of Shape (batch path, explain)
        self._fast = []    # per input: tuple of (a, b, c, d) or None when a shape is not trapezoidal
        for name in INPUTS:
            shapes = [s.build() for s in fuzzy.input(name).sets]
            self._shapes.append(shapes)
            traps = [sh.as_trapezoid() for sh in shapes]
            self._fast.append(tuple(traps) if all(t is not None for t in traps) else None)
        self._tables = []  # (row input idx, col input idx, cells[r][c] = tuple of values, output idxs)
        self._batch = []   # (row idx, col idx, V (R*C, k) array, output idxs)
        index = {n: i for i, n in enumerate(self.names)}
        for t in fuzzy.tables:
            ri, ci = INPUTS.index(t.rows), INPUTS.index(t.columns)
            row_pos = [fuzzy.input(t.rows).set_names.index(s) for s in t.row_sets]
            col_pos = [fuzzy.input(t.columns).set_names.index(s) for s in t.column_sets]
            n_r, n_c = len(fuzzy.input(t.rows).sets), len(fuzzy.input(t.columns).sets)
            # cells indexed by the *input's* set order, so membership index j maps straight to a cell
            cells = [[(0.0,) * len(t.outputs)] * n_c for _ in range(n_r)]
            for i, r in enumerate(row_pos):
                for j, c in enumerate(col_pos):
                    cells[r][c] = tuple(float(values[s]) for s in t.cells[i][j])
            cells_t = tuple(tuple(row) for row in cells)
            outs = tuple(index[o] for o in t.outputs)
            self._tables.append((ri, ci, cells_t, outs))
            V = np.array([[cells_t[r][c][k] for k in range(len(outs))] for r in range(n_r) for c in range(n_c)],
                         dtype=float).reshape(n_r * n_c, len(outs))
            self._batch.append((ri, ci, V, outs, n_r, n_c))
        self.source = _generate_scalar_source(self)
        namespace: dict = {"_mu": [[sh.mu for sh in shapes] for shapes in self._shapes], "_conj": self._conj_scalar}
        exec(compile(self.source, f"<supervisor {id(self):x}>", "exec"), namespace)
        self._compiled = namespace["covariances"]
        # the instance attribute shadows the covariances method below: callers reach the generated
        # function directly, without the method's own frame on every control cycle (same function)
        self.covariances = self._compiled

    # -- scalar path -----------------------------------------------------------------------------
    def _active(self, i: int, x: float) -> list[tuple[int, float]]:
        """(set index, membership) of the sets of input i with membership > 0 at x."""
        out = []
        fast = self._fast[i]
        if fast is None:
            for j, sh in enumerate(self._shapes[i]):
                m = sh.mu(x)
                if m > 0.0:
                    out.append((j, m))
            return out
        j = 0
        for a, b, c, d in fast:
            # trapezoid_mu inlined (membership.py): plateau, rising flank, falling flank
            if b <= x <= c:
                out.append((j, 1.0))
            elif a < x < b:
                out.append((j, (x - a) / (b - a)))
            elif c < x < d:
                out.append((j, (d - x) / (d - c)))
            j += 1
        return out

    def covariances(self, d_min: float, side_product: float, side_min: float) -> tuple[float, ...]:
        """Unscaled R of every controller (``names`` order) for one situation (m, m^2, m)."""
        return self._compiled(d_min, side_product, side_min)

    def covariances_reference(self, d_min: float, side_product: float, side_min: float) -> tuple[float, ...]:
        """The scalar path written as loops over the precompiled tables (the generated code's reference)."""
        active = (self._active(0, d_min), self._active(1, side_product), self._active(2, side_min))
        out = [self._fallback] * len(self.names)
        product = self._product
        conj = self._conj_scalar
        for ri, ci, cells, outs in self._tables:
            rows, cols = active[ri], active[ci]
            den = 0.0
            num = [0.0] * len(outs)
            for r, mr in rows:
                row = cells[r]
                for c, mc in cols:
                    beta = mr * mc if product else conj(mr, mc)
                    den += beta
                    vals = row[c]
                    for k in range(len(outs)):
                        num[k] += beta * vals[k]
            if den > 0.0:
                for k, o in enumerate(outs):
                    out[o] = num[k] / den
        return tuple(out)

    def explain(self, d_min: float, side_product: float, side_min: float) -> list[dict]:
        """The rules that fired (strength > 0), table by table, in table row/column order."""
        x = (d_min, side_product, side_min)
        fired = []
        for t in self.fuzzy.tables:
            ri, ci = INPUTS.index(t.rows), INPUTS.index(t.columns)
            rnames, cnames = self.fuzzy.input(t.rows).set_names, self.fuzzy.input(t.columns).set_names
            for r in t.row_sets:
                mr = self._shapes[ri][rnames.index(r)].mu(x[ri])
                if mr <= 0.0:
                    continue
                for c in t.column_sets:
                    mc = self._shapes[ci][cnames.index(c)].mu(x[ci])
                    beta = self._conj_scalar(mr, mc)
                    if beta > 0.0:
                        fired.append({"table": t.name, "row": r, "column": c, "strength": beta})
        return fired

    # -- batch path ------------------------------------------------------------------------------
    def covariances_batch(self, d_min, side_product, side_min) -> np.ndarray:
        """Unscaled R for n situations: arrays (n,) of m, m^2, m -> array (n, len(names))."""
        xs = [np.atleast_1d(np.asarray(v, dtype=float)) for v in (d_min, side_product, side_min)]
        n = max(x.shape[0] for x in xs)
        xs = [np.broadcast_to(x, (n,)) for x in xs]
        # memberships as (n_sets, n): each set's row contiguous
        mus = [np.stack([sh.mu_array(xs[i]) for sh in self._shapes[i]]) for i in range(3)]
        out = np.full((len(self.names), n), self._fallback, dtype=float)
        for ri, ci, V, outs, n_r, n_c in self._batch:
            mr, mc = mus[ri], mus[ci]
            k = len(outs)
            if self._product:
                # sum_rc mr_r mc_c V_rck = sum_r mr_r (sum_c V_rck mc_c); sum_rc mr_r mc_c = (sum mr)(sum mc)
                W = V.reshape(n_r, n_c, k).transpose(0, 2, 1).reshape(n_r * k, n_c)
                num = (mr[:, None, :] * (W @ mc).reshape(n_r, k, n)).sum(axis=0)
                den = mr.sum(axis=0) * mc.sum(axis=0)
            else:
                beta = self._conj_array(mr[:, None, :], mc[None, :, :]).reshape(n_r * n_c, n)
                num = V.T @ beta
                den = beta.sum(axis=0)
            ok = den > 0.0
            with np.errstate(invalid="ignore", divide="ignore"):
                R = num / den
            for j, o in enumerate(outs):
                out[o] = np.where(ok, R[j], self._fallback)
        return out.T.copy()


def _generate_scalar_source(sup: Supervisor) -> str:
    """Python source of ``covariances(x0, x1, x2)`` with the rule base's numbers written in.

    Why generated code: one control cycle needs all four covariances in a few microseconds; loops over
    tuples spend most of that on interpreter overhead. The generated function computes each set's
    membership into a local (m<input>_<set>, inlined ``trapezoid_mu``), then, for each table, visits
    only the rows and columns whose membership is > 0 and accumulates beta * b for each output. It
    is the same arithmetic in the same order as ``covariances_reference``, so the two agree exactly.
    """
    L = ["def covariances(x0, x1, x2):"]
    for i in range(3):
        fast = sup._fast[i]
        for j in range(len(sup._shapes[i])):
            m, x = f"m{i}_{j}", f"x{i}"
            if fast is None:
                L.append(f"    {m} = _mu[{i}][{j}]({x})")
                continue
            a, b, c, d = (_literal(v) for v in fast[j])
            # trapezoid_mu's branches (plateau b <= x <= c, rising a < x < b, falling c < x < d, else 0)
            # as one ordered walk x < b, x <= c, x < d: with a <= b <= c <= d that is the same function,
            # NaN included (every test False: 0.0), in one to three comparisons instead of up to six
            if fast[j][1] > fast[j][0]:
                L.append(f"    if {x} < {b}:\n        {m} = ({x} - {a}) / ({b} - {a}) if {a} < {x} else 0.0")
            else:
                L.append(f"    if {x} < {b}:\n        {m} = 0.0")
            L.append(f"    elif {x} <= {c}:\n        {m} = 1.0")
            if fast[j][3] > fast[j][2]:
                L.append(f"    elif {x} < {d}:\n        {m} = ({d} - {x}) / ({d} - {c})")
            L.append(f"    else:\n        {m} = 0.0")
    outs_all = [f"R{k}" for k in range(len(sup.names))]
    for t, (ri, ci, cells, outs) in enumerate(sup._tables):
        nums = [f"n{t}_{k}" for k in range(len(outs))]
        L.append(f"    den = 0.0")
        L.append(f"    {' = '.join(nums)} = 0.0")
        for r in range(len(cells)):
            L.append(f"    if m{ri}_{r} > 0.0:")
            for c in range(len(cells[r])):
                beta = f"m{ri}_{r} * m{ci}_{c}" if sup._product else f"_conj(m{ri}_{r}, m{ci}_{c})"
                L.append(f"        if m{ci}_{c} > 0.0:")
                L.append(f"            beta = {beta}")
                L.append(f"            den += beta")
                for k, v in enumerate(cells[r][c]):
                    L.append(f"            {nums[k]} += beta * {v!r}")
        L.append(f"    if den > 0.0:")
        for k, o in enumerate(outs):
            L.append(f"        R{o} = {nums[k]} / den")
        L.append(f"    else:")
        for o in outs:
            L.append(f"        R{o} = {sup._fallback!r}")
    L.append(f"    return ({', '.join(outs_all)},)")
    return "\n".join(L) + "\n"


def _literal(v: float) -> str:
    """A float as Python source; infinity as 1e999 (a constant that parses to inf)."""
    v = float(v)
    return repr(v) if math.isfinite(v) else ("1e999" if v > 0 else "-1e999")
