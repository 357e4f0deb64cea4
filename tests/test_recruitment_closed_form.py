"""Closed-form recruitment on one joint: references derived by hand, not by the solver.

One joint, required torque ``b`` [N·m], muscles with moment arms ``r_i`` [m] and strengths
``F_i`` [N]; ``A_i = r_i F_i`` [N·m] is the torque at full activation.

* min/max with weights w: all ``w_i a_i`` equal to β (every element is at the max in every
  optimum, since the single equation is increasing in each ``a_i``), ``Σ A_i β / w_i = b``.
* ``Σ w a`` (p = 1): all torque from the cheapest element per unit torque, ``argmax A_i / w_i``.
* ``Σ w a^p`` (p > 1): stationarity ``p w_i a_i^{p-1} = ν A_i`` gives
  ``a_i = c (A_i / w_i)^{1/(p-1)}`` with c from ``Σ A_i a_i = b`` (if no bound is active).
"""

from __future__ import annotations

import numpy as np
import pytest

import recruitment as rc

r = np.array([0.05, 0.03, 0.02])  # moment arms [m]
F = np.array([1000.0, 800.0, 1500.0])  # strengths [N]
A = (r * F)[None, :]  # [[50, 24, 30]] N·m
w = np.array([1.0, 0.5, 2.0])


def power_reference(b: float, p: float, weights: np.ndarray) -> np.ndarray:
    shape = (A[0] / weights) ** (1.0 / (p - 1.0))
    return shape * b / float(A[0] @ shape)


@pytest.mark.parametrize("weights", [None, w])
def test_minmax_equal_weighted_activation(weights):
    b = 40.0
    ww = np.ones(3) if weights is None else weights
    beta = b / float(np.sum(A[0] / ww))
    sol = rc.solve(A, [b], rc.MinMax(), weights=weights)
    assert sol.status == "optimal"
    np.testing.assert_allclose(sol.x, beta / ww, rtol=1e-10, atol=1e-12)
    if weights is None:
        np.testing.assert_allclose(sol.x, b / A.sum(), rtol=1e-10)
    assert sol.levels == pytest.approx((beta,), rel=1e-10)
    assert sol.objective == pytest.approx(beta, rel=1e-10)


@pytest.mark.parametrize("weights", [None, w])
def test_linear_uses_cheapest_element(weights):
    b = 20.0
    ww = np.ones(3) if weights is None else weights
    best = int(np.argmax(A[0] / ww))
    expected = np.zeros(3)
    expected[best] = b / A[0, best]
    sol = rc.solve(A, [b], rc.Linear(), weights=weights)
    np.testing.assert_allclose(sol.x, expected, atol=1e-12)
    # with w = (1, 0.5, 2) the cheapest per torque is element 1 (24/0.5 = 48 < 50? no: 50 > 48)
    assert best == 0
    sol2 = rc.solve(A, [b], rc.Linear(), weights=[1.0, 0.4, 2.0])  # 24/0.4 = 60 > 50
    np.testing.assert_allclose(sol2.x, [0.0, b / 24.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("p", [1.5, 2.0, 3.0, 5.0])
@pytest.mark.parametrize("weights", [None, w])
def test_power_closed_form(p, weights):
    b = 40.0
    ww = np.ones(3) if weights is None else weights
    expected = power_reference(b, p, ww)
    assert np.all((expected > 0.0) & (expected < 1.0))  # bounds inactive: formula valid
    crit = rc.Quadratic() if p == 2.0 else rc.Polynomial(p)
    sol = rc.solve(A, [b], crit, weights=weights)
    assert sol.status == "optimal"
    np.testing.assert_allclose(sol.x, expected, rtol=1e-8, atol=1e-12)
    assert sol.objective == pytest.approx(float(np.sum(ww * expected**p)), rel=1e-8)
    if p == 2.0:
        np.testing.assert_allclose(sol.x / sol.x[0], (A[0] / ww) / (A[0, 0] / ww[0]), rtol=1e-9)


def test_quadratic_upper_bound_active():
    # p = 2 without bounds would give a_0 = 50 * 95 / 3976 ~ 1.19 > 1.
    b = 95.0
    unbounded = power_reference(b, 2.0, np.ones(3))
    assert unbounded[0] > 1.0
    # With a_0 = 1 the remaining torque is shared by elements 1, 2 as a_i ∝ A_i.
    rest = b - A[0, 0]
    share = A[0, 1:] * rest / float(A[0, 1:] @ A[0, 1:])
    expected = np.concatenate([[1.0], share])
    assert np.all(share < 1.0)
    for crit in (rc.Quadratic(), rc.Polynomial(3.0)):
        sol = rc.solve(A, [b], crit)
        assert sol.x[0] == pytest.approx(1.0, abs=1e-12)
        if crit == rc.Quadratic():
            np.testing.assert_allclose(sol.x, expected, rtol=1e-9)
        else:  # p = 3: the rest shared as sqrt(A_i)
            s = np.sqrt(A[0, 1:])
            np.testing.assert_allclose(sol.x[1:], s * rest / float(A[0, 1:] @ s), rtol=1e-8)


def test_linear_upper_bound_active():
    b = 60.0  # more than the best element (50) can give
    sol = rc.solve(A, [b], rc.Linear())
    np.testing.assert_allclose(sol.x, [1.0, 0.0, 10.0 / 30.0], atol=1e-12)


def test_minmax_with_capped_element_needs_two_levels():
    # Element 0 is capped at 0.3; the others then share equally at level 1 and element 0 is
    # sub-maximal, determined at its cap in the second level.
    b = 40.0
    upper = np.array([0.3, 1.0, 1.0])
    beta1 = (b - 0.3 * A[0, 0]) / (A[0, 1] + A[0, 2])
    assert beta1 > 0.3
    sol = rc.solve(A, [b], rc.MinMax(), upper=upper)
    np.testing.assert_allclose(sol.x, [0.3, beta1, beta1], rtol=1e-10)
    assert sol.levels == pytest.approx((beta1, 0.3), rel=1e-9)


def test_minmax_zero_load_all_at_lower_bounds():
    lower = np.array([0.0, 0.1, 0.0])
    B = np.array([[1.0]])  # a free torque source absorbs the lower bound's torque
    sol = rc.solve(A, [0.0], rc.MinMax(), lower=lower, B=B)
    np.testing.assert_allclose(sol.x, lower, atol=1e-12)
    assert sol.free[0] == pytest.approx(-0.1 * A[0, 1], abs=1e-9)


def test_minmax_aux_matches_strict_for_small_aux():
    b = 40.0
    strict = rc.solve(A, [b], rc.MinMax())
    aux = rc.solve(A, [b], rc.MinMax(aux=1e-4))
    np.testing.assert_allclose(aux.x, strict.x, atol=1e-12)  # unique and equal here


def test_linear_and_quadratic_are_polynomials():
    assert rc.Linear() == rc.Polynomial(1)
    assert rc.Quadratic() == rc.Polynomial(2.0)
    with pytest.raises(ValueError, match="p must be"):
        rc.Polynomial(0.5)
    with pytest.raises(ValueError, match="aux"):
        rc.MinMax(aux=-1.0)
