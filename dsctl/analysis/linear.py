"""The linear systems of the analyses,  x_i = sum_j A[i][j] x_j + b_i  over a substochastic A: sparse
Gaussian elimination in rationals or, for small systems, in floats (pure Python: no numpy to import);
scipy's sparse solver for large float systems."""

from __future__ import annotations

import heapq

from ..numbers import ZERO, Rational
from .mdp import Number


def _solve_exact(rows: dict[int, dict[int, Rational]], rhs: dict[int, Rational]) -> dict[int, Rational]:
    """Solve  x_i = sum_j rows[i][j] x_j + rhs[i]  over the states in ``rows`` (a contraction), by
    sparse Gaussian elimination in rationals."""
    return _eliminate(rows, rhs, ZERO)  # type: ignore[arg-type, return-value]


def _eliminate(rows: dict[int, dict[int, Number]], rhs: dict[int, Number], zero: Number) -> dict[int, Number]:
    """Sparse Gaussian elimination of  (I - A) x = b,  fewest occurrences first (small fill-in), in
    the arithmetic of ``zero``: rationals, or floats for small systems (I - A of a substochastic A
    needs no pivoting)."""
    eq: dict[int, dict[int, Number]] = {}
    b: dict[int, Number] = {}
    for i, row in rows.items():
        r = {j: -p for j, p in row.items() if p}
        r[i] = r.get(i, zero) + 1
        eq[i] = r
        b[i] = rhs.get(i, zero)
    cols: dict[int, set[int]] = {}
    for i, r in eq.items():
        for j in r:
            cols.setdefault(j, set()).add(i)
    order: list[int] = []
    remaining = set(eq)
    # the variable with the fewest occurrences first, from a heap of (occurrences, variable) whose
    # stale entries are skipped
    heap = [(len(cols.get(k, ())), k) for k in remaining]
    heapq.heapify(heap)
    while remaining:
        c, i = heapq.heappop(heap)
        if i not in remaining:
            continue
        now = len(cols.get(i, ()))
        if now != c:
            heapq.heappush(heap, (now, i))
            continue
        remaining.discard(i)
        order.append(i)
        piv_row = eq[i]
        piv = piv_row.get(i, zero)
        if piv == 0:
            raise ArithmeticError("singular system")
        inv = 1 / piv
        piv_row = {j: v * inv for j, v in piv_row.items()}
        piv_row[i] = zero + 1  # exactly (in floats v * (1 / v) need not be 1)
        eq[i] = piv_row
        b[i] *= inv
        for k in list(cols.get(i, ())):
            if k == i or k not in remaining:
                continue
            rk = eq[k]
            f = rk.pop(i, None)
            if not f:
                continue
            cols[i].discard(k)
            for j, v in piv_row.items():
                if j == i:
                    continue
                nv = rk.get(j, zero) - f * v
                if nv:
                    rk[j] = nv
                    col = cols.setdefault(j, set())
                    if k not in col:
                        col.add(k)
                        if j in remaining:
                            heapq.heappush(heap, (len(col), j))
                else:
                    rk.pop(j, None)
                    cols.get(j, set()).discard(k)
            b[k] -= f * b[i]
    x: dict[int, Number] = {}
    for i in reversed(order):
        r = eq[i]
        val = b[i]
        for j, v in r.items():
            if j != i:
                val -= v * x[j]
        x[i] = val
    return x


def _solve_float(rows: dict[int, dict[int, float]], rhs: dict[int, float]) -> dict[int, float]:
    idx = {s: k for k, s in enumerate(rows)}
    n = len(idx)
    if n == 0:
        return {}

    if n <= SMALL:
        # no numpy or BLAS for a small system: their import costs more than the solve
        return {s: float(v) for s, v in _eliminate(rows, rhs, 0.0).items()}  # type: ignore[arg-type]
    import numpy as np
    from scipy.sparse import csr_matrix, identity
    from scipy.sparse.linalg import spsolve

    ri, ci, vals = [], [], []
    for s, row in rows.items():
        for t, p in row.items():
            ri.append(idx[s])
            ci.append(idx[t])
            vals.append(p)
    mat = identity(n, format="csr") - csr_matrix((vals, (ri, ci)), shape=(n, n))
    bvec = np.array([rhs.get(s, 0.0) for s in rows])
    sol = spsolve(mat.tocsc(), bvec)
    return {s: float(sol[idx[s]]) for s in rows}


SMALL = 2000
"""Systems up to this many unknowns are solved in pure Python (sparse elimination), larger ones by
scipy's sparse solver."""


def solve(rows: dict[int, dict[int, Number]], rhs: dict[int, Number], exact: bool) -> dict[int, Number]:
    """Solve  x_i = sum_j rows[i][j] x_j + rhs[i]  over the states in ``rows``: in rationals when
    ``exact``, else in floats."""
    if exact:
        return dict(_solve_exact(rows, rhs))  # type: ignore[arg-type]
    return dict(_solve_float(rows, rhs))  # type: ignore[arg-type]
