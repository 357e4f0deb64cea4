"""Random feasible problems against independent references (cvxpy + Clarabel, scipy).

Problems (seeded): k = 6 equations, n = 30 activations with mixed-sign moment arms (a third of
them end at 0), m = 4 free variables of which two are ≥ 0.

Reference for the power criteria. cvxpy + Clarabel (power / second-order cones) stops at a
relative gap of ~1e-10 of the objective, which for p = 5 leaves activations of small elements
(where ``a^5`` is flat) uncertain by up to ~1e-5. So the reference is made exact independently of
the package: take Clarabel's active set and solve the remaining smooth KKT equations with
``scipy.optimize.root``; verify that the polished point is feasible and has multipliers of the
right signs (then it is *the* optimum, the criterion being strictly convex); compare to 1e-8.
The raw Clarabel point must agree to the accuracy Clarabel reaches, and our objective must not
be worse than Clarabel's.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np
import pytest
from scipy.optimize import root

import recruitment as rc

K, N, M = 6, 30, 4


def make_problem(seed: int):
    rng = np.random.default_rng(seed)
    A = rng.normal(0.0, 0.05, (K, N)) * rng.uniform(200.0, 2000.0, N)  # moment arm × strength
    B = rng.normal(0.0, 1.0, (K, M))
    a_true = rng.uniform(0.1, 0.5, N)
    lam_true = rng.normal(0.0, 100.0, M)
    lam_true[:2] = np.abs(lam_true[:2])
    b = A @ a_true + B @ lam_true
    w = rng.uniform(0.5, 2.0, N)
    free_lower = np.array([0.0, 0.0, -np.inf, -np.inf])
    return A, B, b, w, free_lower


def clarabel_power(A, B, b, w, p, free_cost=None):
    # Independent formulation, with its own row scaling (Clarabel is sensitive to it).
    d = 1.0 / np.abs(np.hstack([A, B])).max(axis=1)
    a = cp.Variable(N)
    lam = cp.Variable(M)
    obj = cp.sum(cp.multiply(w, cp.power(a, p))) if p != 2 else cp.sum(cp.multiply(w, a**2))
    if free_cost is not None:
        obj = obj + cp.sum(cp.multiply(free_cost, lam**2))
    cons = [cp.multiply(d, A @ a + B @ lam) == d * b, a >= 0, a <= 1, lam[:2] >= 0]
    prob = cp.Problem(cp.Minimize(obj), cons)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prob.solve(
            solver="CLARABEL", tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11, max_iter=500
        )
    assert prob.status in ("optimal", "optimal_inaccurate")
    return np.asarray(a.value), np.asarray(lam.value)


def polish_kkt(A, B, b, w, p, a0, lam0):
    """Exact KKT point near Clarabel's solution: active-set iteration + scipy root + sign checks.

    Starts from Clarabel's active set (activations below 1e-6 at 0, above 1 − 1e-6 at 1, the
    sign-constrained λ below 1e-6 at 0), solves the smooth KKT equations of the rest, and moves
    an index between the sets while a bound or a multiplier sign is violated.
    """
    zero = a0 < 1e-6
    full = a0 > 1.0 - 1e-6
    lam_zero = np.zeros(M, dtype=bool)
    lam_zero[:2] = lam0[:2] < 1e-6 * max(1.0, np.abs(lam0).max())
    a_start, lam_start = a0.copy(), lam0.copy()
    for _ in range(20):
        a, lam, y = _solve_on_active_set(A, B, b, w, p, zero, full, lam_zero, a_start, lam_start)
        scale = np.abs(A.T @ y).max()
        free_a = ~(zero | full)
        changed = False
        # activations leaving [0, 1] join the bound; bound multipliers of the wrong sign leave it
        for i in np.flatnonzero(free_a & (a <= 0.0)):
            zero[i], changed = True, True
        for i in np.flatnonzero(free_a & (a >= 1.0)):
            full[i], changed = True, True
        for i in np.flatnonzero(zero & (A.T @ y < -1e-9 * scale)):
            zero[i], changed = False, True
            a_start[i] = 1e-8
        for i in np.flatnonzero(full & (p * w + A.T @ y > 1e-9 * scale)):
            full[i], changed = False, True
        for j in np.flatnonzero(~lam_zero[:2] & (lam[:2] < 0.0)):
            lam_zero[j], changed = True, True
        for j in np.flatnonzero(lam_zero & (B.T @ y < -1e-9 * scale)):
            lam_zero[j], changed = False, True
        if not changed:
            return a, lam
        a_start, lam_start = np.clip(a, 1e-8, 1.0), lam
    raise AssertionError("active-set polish did not settle")


def _solve_on_active_set(A, B, b, w, p, zero, full, lam_zero, a0, lam0):
    free_a = ~(zero | full)
    free_l = ~lam_zero
    nf, nl = int(free_a.sum()), int(free_l.sum())
    Af, Bf = A[:, free_a], B[:, free_l]
    rhs = b - A[:, full].sum(axis=1)

    def unpack(v):
        return v[:nf], v[nf : nf + nl], v[nf + nl :]

    def F(v):
        af, lf, y = unpack(v)
        return np.concatenate(
            [
                p * w[free_a] * np.abs(af) ** (p - 1.0) * np.sign(af) + Af.T @ y,
                Bf.T @ y,
                Af @ af + Bf @ lf - rhs,
            ]
        )

    def J(v):
        af, _, _ = unpack(v)
        top = np.hstack(
            [np.diag(p * (p - 1.0) * w[free_a] * np.abs(af) ** (p - 2.0)), np.zeros((nf, nl)), Af.T]
        )
        mid = np.hstack([np.zeros((nl, nf + nl)), Bf.T])
        bot = np.hstack([Af, Bf, np.zeros((K, K))])
        return np.vstack([top, mid, bot])

    af0 = np.maximum(a0[free_a], 1e-8)
    g0 = p * w[free_a] * af0 ** (p - 1.0)
    y0 = np.linalg.lstsq(np.vstack([Af.T, Bf.T]), -np.concatenate([g0, np.zeros(nl)]), rcond=None)[
        0
    ]
    sol = root(
        F, np.concatenate([af0, lam0[free_l], y0]), jac=J, method="hybr", options={"xtol": 1e-13}
    )
    # "success" may be False only because xtol cannot be met in floating point: check F.
    assert np.max(np.abs(F(sol.x))) < 1e-9
    af, lf, y = unpack(sol.x)
    a = np.zeros(N)
    a[full] = 1.0
    a[free_a] = af
    lam = np.zeros(M)
    lam[free_l] = lf
    return a, lam, y


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("p", [1.5, 2.0, 3.0, 5.0])
def test_power_against_clarabel_and_exact_kkt(seed, p):
    A, B, b, w, flo = make_problem(seed)
    crit = rc.Quadratic() if p == 2.0 else rc.Polynomial(p)
    sol = rc.solve(A, b, crit, weights=w, B=B, free_lower=flo)
    assert sol.status == "optimal"
    a_cl, lam_cl = clarabel_power(A, B, b, w, p)
    a_ref, lam_ref = polish_kkt(A, B, b, w, p, a_cl, lam_cl)
    np.testing.assert_allclose(sol.x, a_ref, atol=1e-8)
    np.testing.assert_allclose(sol.free, lam_ref, rtol=1e-6, atol=1e-6)
    raw_tol = {1.5: 2e-6, 2.0: 1e-6, 3.0: 5e-6, 5.0: 5e-5}[p]  # Clarabel's own accuracy
    np.testing.assert_allclose(sol.x, np.clip(a_cl, 0, 1), atol=raw_tol)
    f = np.sum(w * np.abs(sol.x) ** p)
    assert f <= np.sum(w * np.clip(a_cl, 0, 1) ** p) + 1e-12
    assert sol.objective == pytest.approx(f, rel=1e-12)
    assert sol.equality_residual < 1e-7
    assert max(sol.kkt) < 1e-8
    # one QP (p = 2), else one interior-point run of the whole criterion (the direct path)
    # or, where that run is refused, the Newton QPs
    assert sol.solver == "interior" and (p != 2.0 or sol.iterations == 1)
    # the Newton / sequential-QP path with proxsuite: the same point
    sqp = rc.solve(A, b, crit, weights=w, B=B, free_lower=flo, solver="proxsuite")
    assert sqp.status == "optimal" and (p == 2.0 or sqp.iterations > 1)
    np.testing.assert_allclose(sol.x, sqp.x, atol=1e-8)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_minmax_beta_against_cvxpy_lp(seed):
    A, B, b, w, flo = make_problem(seed)
    sol = rc.solve(A, b, rc.MinMax(), weights=w, B=B, free_lower=flo)
    a, lam, t = cp.Variable(N), cp.Variable(M), cp.Variable()
    prob = cp.Problem(
        cp.Minimize(t), [A @ a + B @ lam == b, a >= 0, a <= 1, lam[:2] >= 0, cp.multiply(w, a) <= t]
    )
    prob.solve(solver="CLARABEL")
    assert sol.levels[0] == pytest.approx(prob.value, rel=1e-7, abs=1e-9)
    assert np.max(w * sol.x) == pytest.approx(sol.levels[0], abs=1e-9)
    assert sol.equality_residual < 1e-7
    assert max(sol.kkt) < 1e-8
    assert all(x > y for x, y in zip(sol.levels, sol.levels[1:], strict=False))


@pytest.mark.parametrize("seed", [0, 1])
def test_linear_objective_against_cvxpy_lp(seed):
    A, B, b, w, flo = make_problem(seed)
    sol = rc.solve(A, b, rc.Linear(), weights=w, B=B, free_lower=flo)
    a, lam = cp.Variable(N), cp.Variable(M)
    prob = cp.Problem(cp.Minimize(w @ a), [A @ a + B @ lam == b, a >= 0, a <= 1, lam[:2] >= 0])
    prob.solve(solver="CLARABEL")
    assert sol.objective == pytest.approx(prob.value, rel=1e-7)
    assert max(sol.kkt) < 1e-8


@pytest.mark.parametrize("seed", [0, 1])
def test_minmax_aux_against_cvxpy_qp(seed):
    A, B, b, w, flo = make_problem(seed)
    eps = 1e-2
    sol = rc.solve(A, b, rc.MinMax(aux=eps), weights=w, B=B, free_lower=flo)
    a, lam, t = cp.Variable(N), cp.Variable(M), cp.Variable()
    d = 1.0 / np.abs(np.hstack([A, B])).max(axis=1)
    prob = cp.Problem(
        cp.Minimize(t + 0.5 * eps * cp.sum(cp.multiply(w, a**2))),
        [
            cp.multiply(d, A @ a + B @ lam) == d * b,
            a >= 0,
            a <= 1,
            lam[:2] >= 0,
            cp.multiply(w, a) <= t,
        ],
    )
    prob.solve(solver="CLARABEL", tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    np.testing.assert_allclose(sol.x, a.value, atol=1e-6)
    assert sol.objective == pytest.approx(prob.value, rel=1e-8)


def test_free_cost_quadratic_and_absolute():
    A, B, b, w, flo = make_problem(3)
    c = np.array([0.0, 1e-4, 1e-3, 0.0])
    sol = rc.solve(A, b, rc.Quadratic(), weights=w, B=B, free_lower=flo, free_cost=c)
    a_cl, lam_cl = clarabel_power(A, B, b, w, 2.0, free_cost=c)
    np.testing.assert_allclose(sol.x, a_cl, atol=1e-6)
    np.testing.assert_allclose(sol.free, lam_cl, rtol=1e-5, atol=1e-4)
    expected = np.sum(w * sol.x**2) + np.sum(c * sol.free**2)
    assert sol.objective == pytest.approx(expected, rel=1e-12)
    # LP-type: Σ w a + Σ c |λ|
    lin = rc.solve(A, b, rc.Linear(), weights=w, B=B, free_lower=flo, free_cost=c)
    a, lam = cp.Variable(N), cp.Variable(M)
    prob = cp.Problem(
        cp.Minimize(w @ a + c @ cp.abs(lam)), [A @ a + B @ lam == b, a >= 0, a <= 1, lam[:2] >= 0]
    )
    prob.solve(solver="CLARABEL")
    assert lin.objective == pytest.approx(prob.value, rel=1e-7)
    # and the free cost actually changes the answer
    plain = rc.solve(A, b, rc.Linear(), weights=w, B=B, free_lower=flo)
    assert lin.objective > plain.objective + 1e-6


def test_polynomial_approaches_strict_minmax_as_p_grows():
    # Weights 1: Σ w a^p = Σ (w^{1/p} a)^p tends to min/max with weights 1, not w.
    A, B, b, _, flo = make_problem(1)
    strict = rc.solve(A, b, rc.MinMax(), B=B, free_lower=flo)
    assert len(strict.levels) > 1  # a unique, genuinely lexicographic limit
    errors = []
    for p in (2, 4, 8, 16, 32):
        sol = rc.solve(A, b, rc.Polynomial(p), B=B, free_lower=flo)
        assert sol.status == "optimal"
        errors.append(float(np.max(np.abs(sol.x - strict.x))))
    assert all(e2 < e1 for e1, e2 in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 0.01 and errors[-1] < 0.2 * errors[0], errors
