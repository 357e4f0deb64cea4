"""Strict min/max: uniqueness, order independence, brute-force lexicographic reference.

The brute force is independent of the package: scipy's ``linprog`` (HiGHS interior point, a
fresh dense model per LP) solves the level LP, then for *every* remaining element the LP
``min w_i a_i`` over that level's optimal face; elements whose minimum equals β* are the forced
ones. That is n LPs per level -- fine for n = 12.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import recruitment as rc

K, N, M = 3, 12, 1


def make_problem(seed: int):
    rng = np.random.default_rng(seed)
    A = rng.normal(0.0, 1.0, (K, N)) * rng.uniform(0.5, 2.0, N)
    B = rng.normal(0.0, 1.0, (K, M))
    b = A @ rng.uniform(0.0, 0.5, N) + B @ np.abs(rng.normal(0.0, 1.0, M))
    w = rng.uniform(0.5, 2.0, N)
    return A, B, b, w


def brute_force_lexicographic(A, B, b, w):
    k, n = A.shape
    m = B.shape[1]
    fixed = np.full(n, np.nan)
    levels = []
    remaining = list(range(n))
    while remaining:
        # variables [a (n), λ (m), β]; λ ≥ 0 as in the problems below
        bounds = [(v, v) if not np.isnan(v) else (0.0, 1.0) for v in fixed]
        bounds += [(0.0, None)] * m + [(None, None)]
        A_eq = np.hstack([A, B, np.zeros((k, 1))])
        rows = np.zeros((len(remaining), n + m + 1))
        for r, i in enumerate(remaining):
            rows[r, i], rows[r, -1] = w[i], -1.0
        c = np.zeros(n + m + 1)
        c[-1] = 1.0
        lp = linprog(
            c,
            A_ub=rows,
            b_ub=np.zeros(len(remaining)),
            A_eq=A_eq,
            b_eq=b,
            bounds=bounds,
            method="highs-ipm",
        )
        assert lp.status == 0
        beta = lp.x[-1]
        levels.append(beta)
        bounds_face = bounds[:-1] + [(None, beta + 1e-10)]
        forced = []
        for i in remaining:
            ci = np.zeros(n + m + 1)
            ci[i] = w[i]
            lpi = linprog(
                ci,
                A_ub=rows,
                b_ub=np.zeros(len(remaining)),
                A_eq=A_eq,
                b_eq=b,
                bounds=bounds_face,
                method="highs-ipm",
            )
            assert lpi.status == 0
            if lpi.fun >= beta - 1e-7:
                forced.append(i)
        assert forced
        for i in forced:
            fixed[i] = beta / w[i]
            remaining.remove(i)
    return fixed, levels


@pytest.mark.parametrize("seed", range(5))
def test_equals_brute_force_lexicographic(seed):
    A, B, b, w = make_problem(seed)
    sol = rc.solve(A, b, rc.MinMax(), weights=w, B=B, free_lower=0.0)
    ref, levels = brute_force_lexicographic(A, B, b, w)
    np.testing.assert_allclose(sol.x, ref, atol=1e-7)
    np.testing.assert_allclose(sol.levels, levels, atol=1e-7)
    assert len(sol.levels) > 1  # several levels actually occur
    assert max(sol.kkt) < 1e-9
    # sub-maximal elements exist: the plain LP optimum leaves them undetermined
    assert np.sum(w * sol.x < sol.levels[0] - 1e-6) >= N // 3


@pytest.mark.parametrize("seed", range(5))
def test_order_independent(seed):
    A, B, b, w = make_problem(seed)
    base = rc.solve(A, b, rc.MinMax(), weights=w, B=B, free_lower=0.0)
    rng = np.random.default_rng(1000 + seed)
    for _ in range(4):
        perm = rng.permutation(N)
        sol = rc.solve(A[:, perm], b, rc.MinMax(), weights=w[perm], B=B, free_lower=0.0)
        x = np.empty(N)
        x[perm] = sol.x
        np.testing.assert_allclose(x, base.x, atol=1e-10)
        np.testing.assert_allclose(sol.levels, base.levels, atol=1e-12)
    # rows in another order too
    rows = rng.permutation(K)
    sol = rc.solve(A[rows], b[rows], rc.MinMax(), weights=w, B=B[rows], free_lower=0.0)
    np.testing.assert_allclose(sol.x, base.x, atol=1e-10)


def test_many_levels_on_larger_problem():
    rng = np.random.default_rng(7)
    k, n = 6, 40
    A = rng.normal(0.0, 1.0, (k, n))
    b = A @ rng.uniform(0.0, 0.4, n)
    sol = rc.solve(A, b, rc.MinMax())
    assert len(sol.levels) >= 3
    assert all(x > y for x, y in zip(sol.levels, sol.levels[1:], strict=False))
    # every activation sits at one of the levels (weights 1), or at its lower bound 0
    dist = np.min(np.abs(sol.x[:, None] - np.array(sol.levels)[None, :]), axis=1)
    assert np.all((dist < 1e-8) | (sol.x < 1e-12))
    # the maximum is the first level, and it is the LP optimum
    assert np.max(sol.x) == pytest.approx(sol.levels[0], abs=1e-10)


def test_zero_column_is_undetermined_and_at_lower_bound():
    A, B, b, w = make_problem(0)
    A2 = np.hstack([A, np.zeros((K, 1))])
    sol = rc.solve(
        A2,
        b,
        rc.MinMax(),
        lower=np.r_[np.zeros(N), 0.05],
        weights=np.r_[w, 1.0],
        B=B,
        free_lower=0.0,
    )
    assert sol.undetermined == (N,)
    assert sol.x[N] == 0.05
    assert "undetermined" in sol.message
    base = rc.solve(A, b, rc.MinMax(), weights=w, B=B, free_lower=0.0)
    np.testing.assert_allclose(sol.x[:N], base.x, atol=1e-10)


def test_free_cost_in_first_level():
    A, B, b, w = make_problem(2)
    c = 0.05
    sol = rc.solve(A, b, rc.MinMax(), weights=w, B=B, free_lower=0.0, free_cost=c)
    # min β + c λ: with scipy
    k, n = A.shape
    rows = np.hstack([np.diag(w), np.zeros((n, 1)), -np.ones((n, 1))])
    lp = linprog(
        np.r_[np.zeros(n), c, 1.0],
        A_ub=rows,
        b_ub=np.zeros(n),
        A_eq=np.hstack([A, B, np.zeros((k, 1))]),
        b_eq=b,
        bounds=[(0, 1)] * n + [(0, None), (None, None)],
        method="highs-ipm",
    )
    assert sol.objective == pytest.approx(lp.fun, abs=1e-8)
    assert sol.objective == pytest.approx(np.max(w * sol.x) + c * abs(sol.free[0]), abs=1e-12)
