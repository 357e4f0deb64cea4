"""Muscle decomposition (seed section 3.6, Holmberg & Klarbring 2012), checked numerically.

A two-joint model with four muscles; muscle 0 is split into k elements with identical moment
arms and strengths summing to the original. With :func:`recruitment.decomposition_weights` the
anatomical muscle's total force and every other muscle's force must be unchanged; with plain
per-element weights 1 the total force changes for polynomial criteria (the seed's finding).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import recruitment as rc

# moment arms [m] of four muscles about two joints, strengths [N], joint torques [N·m]
R = np.array([[0.04, 0.03, -0.02, 0.01], [0.02, -0.01, 0.03, 0.035]])
F = np.array([1200.0, 900.0, 1500.0, 700.0])
b = np.array([38.0, 41.0])
SPLITS = {
    "2 equal": np.array([0.5, 0.5]),
    "3 unequal": np.array([0.2, 0.3, 0.5]),
    "5 unequal": np.array([0.1, 0.15, 0.2, 0.25, 0.3]),
    "5 equal": np.full(5, 0.2),
}
CRITERIA = [rc.Polynomial(1.5), rc.Quadratic(), rc.Polynomial(3.0), rc.Polynomial(5.0), rc.MinMax()]


def decomposed(fractions):
    strengths = np.concatenate([F[0] * fractions, F[1:]])
    groups = ["m0"] * fractions.size + ["m1", "m2", "m3"]
    arms = np.hstack([np.repeat(R[:, :1], fractions.size, axis=1), R[:, 1:]])
    return arms * strengths, strengths, groups


def forces(sol, strengths, k):
    f = sol.x * strengths
    return np.concatenate([[f[:k].sum()], f[k:]])


@pytest.mark.parametrize("crit", CRITERIA, ids=repr)
@pytest.mark.parametrize("split", SPLITS, ids=str)
def test_decomposition_weights_preserve_forces(crit, split):
    fractions = SPLITS[split]
    k = fractions.size
    whole = rc.solve(R * F, b, crit)
    assert whole.status == "optimal" and np.all(whole.x > 1e-3) and np.all(whole.x < 1.0)
    A, strengths, groups = decomposed(fractions)
    w = rc.decomposition_weights(strengths, groups, crit)
    sol = rc.solve(A, b, crit, weights=w)
    assert sol.status == "optimal"
    np.testing.assert_allclose(forces(sol, strengths, k), whole.x * F, rtol=1e-6)
    # the elements share in proportion to strength: equal activations, that of the muscle
    np.testing.assert_allclose(sol.x[:k], whole.x[0], rtol=1e-6)
    # and the criterion value is that of the undecomposed model
    assert sol.objective == pytest.approx(whole.objective, rel=1e-6)


@pytest.mark.parametrize("crit", CRITERIA[:4], ids=repr)
@pytest.mark.parametrize("split", SPLITS, ids=str)
def test_plain_element_weights_change_the_total_force(crit, split):
    fractions = SPLITS[split]
    k = fractions.size
    whole = rc.solve(R * F, b, crit)
    A, strengths, _ = decomposed(fractions)
    sol = rc.solve(A, b, crit, weights=rc.element_weights(strengths))
    total = forces(sol, strengths, k)[0]
    # the split muscle carries markedly less: its elements' costs add up to more
    assert total < (1.0 - 0.05) * whole.x[0] * F[0]


def test_minmax_needs_no_special_weights():
    fractions = SPLITS["3 unequal"]
    A, strengths, groups = decomposed(fractions)
    assert np.all(rc.decomposition_weights(strengths, groups, rc.MinMax()) == 1.0)
    assert np.all(rc.decomposition_weights(strengths, groups, np.inf) == 1.0)
    whole = rc.solve(R * F, b, rc.MinMax())
    sol = rc.solve(A, b, rc.MinMax(), weights=rc.element_weights(strengths))
    np.testing.assert_allclose(forces(sol, strengths, 3), whole.x * F, rtol=1e-8)


@pytest.mark.parametrize("p", [1.5, 2.0, 3.0, 5.0])
def test_derivation_optimal_split_and_cost(p):
    # For a fixed total F, min Σ (F_j / M_j)^p s.t. Σ F_j = F with M_j = N (N_j/N)^{(p-1)/p}
    # costs (F/N)^p and shares in proportion to strength -- by a generic optimizer.
    Nj = np.array([300.0, 500.0, 200.0])
    Ntot = Nj.sum()
    M = rc.decomposition_factors(Nj, ["x"] * 3, p)
    np.testing.assert_allclose(M, Ntot * (Nj / Ntot) ** ((p - 1.0) / p), rtol=1e-14)
    Ftot = 420.0
    res = minimize(
        lambda f: np.sum((f / M) ** p) / (Ftot / Ntot) ** p,
        x0=np.full(3, Ftot / 3),
        jac=lambda f: p * (f / M) ** (p - 1.0) / M / (Ftot / Ntot) ** p,
        constraints=[{"type": "eq", "fun": lambda f: f.sum() - Ftot, "jac": lambda f: np.ones(3)}],
        bounds=[(0.0, None)] * 3,
        method="SLSQP",
        options={"ftol": 1e-15},
    )
    assert res.success
    np.testing.assert_allclose(res.x, Ftot * Nj / Ntot, rtol=1e-5)
    assert res.fun == pytest.approx(1.0, rel=1e-9)
    # the same in activation form: weights (N_j/M_j)^p = N_j/N
    w = rc.decomposition_weights(Nj, ["x"] * 3, p)
    np.testing.assert_allclose(w, (Nj / M) ** p, rtol=1e-12)
    np.testing.assert_allclose(w, Nj / Ntot, rtol=1e-14)


def test_weights_validation_and_groups():
    w = rc.decomposition_weights([100.0, 300.0, 50.0], ["a", "a", "b"], 2.0)
    np.testing.assert_allclose(w, [0.25, 0.75, 1.0])
    np.testing.assert_allclose(rc.decomposition_weights([1.0, 2.0], None, 3.0), [1.0, 1.0])
    with pytest.raises(ValueError, match="strengths"):
        rc.decomposition_weights([1.0, -2.0], None, 2.0)
    with pytest.raises(ValueError, match="groups"):
        rc.decomposition_weights([1.0, 2.0], ["a"], 2.0)
    with pytest.raises(ValueError, match="p must be"):
        rc.decomposition_weights([1.0], None, 0.5)
