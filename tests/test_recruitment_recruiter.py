"""The persistent Recruiter: warm-started frames equal fresh one-shot solves; solver paths agree."""

from __future__ import annotations

import numpy as np
import pytest

import recruitment as rc
from recruitment.interior import InteriorPointBackend
from recruitment.solvers import HighsBackend, QpsolversBackend

K, N, M, T = 6, 30, 4, 12
FREE_LOWER = np.array([0.0, 0.0, -np.inf, -np.inf])


def frames(seed=0):
    """Slowly varying frames: moment arms, free directions and loads drift sinusoidally."""
    rng = np.random.default_rng(seed)
    R0 = rng.normal(0.0, 0.04, (K, N))
    R1 = rng.normal(0.0, 0.005, (K, N))
    strength = rng.uniform(300.0, 2000.0, N)
    B0, B1 = rng.normal(0.0, 1.0, (K, M)), rng.normal(0.0, 0.1, (K, M))
    a0 = rng.uniform(0.05, 0.4, N)
    lam0 = rng.normal(0.0, 100.0, M)
    lam0[:2] = np.abs(lam0[:2])
    for t in range(T):
        s = np.sin(2.0 * np.pi * t / T)
        A = (R0 + R1 * s) * strength
        B = B0 + B1 * s
        yield A, B, A @ (a0 * (1.0 + 0.2 * s)) + B @ (lam0 * (1.0 + 0.1 * s))


CRITERIA = [
    rc.Quadratic(),
    rc.Polynomial(3.0),
    rc.Polynomial(1.5),
    rc.Linear(),
    rc.MinMax(),
    rc.MinMax(aux=1e-2),
]


@pytest.mark.parametrize("crit", CRITERIA, ids=repr)
def test_warm_recruiter_equals_fresh_solves(crit):
    w = np.linspace(0.5, 1.5, N)
    rec = rc.Recruiter(crit, N, K, M)
    backend = None
    for A, B, b in frames():
        warm = rec.solve(A, b, weights=w, B=B, free_lower=FREE_LOWER)
        fresh = rc.solve(A, b, crit, weights=w, B=B, free_lower=FREE_LOWER)
        assert warm.status == fresh.status == "optimal"
        np.testing.assert_allclose(warm.x, fresh.x, atol=1e-8)
        np.testing.assert_allclose(warm.free, fresh.free, rtol=1e-7, atol=1e-6)
        assert warm.objective == pytest.approx(fresh.objective, rel=1e-7, abs=1e-12)
        backend = backend or rec.backend
        assert rec.backend is backend  # one solver object for all frames
    expected = HighsBackend if rc.is_lp(crit) else InteriorPointBackend
    assert isinstance(backend, expected)


def test_proxsuite_is_initialized_once_and_warm_started():
    rec = rc.Recruiter(rc.Polynomial(3.0), N, K, M, solver="proxsuite")
    qp_objects, newton_steps = set(), []
    for A, B, b in frames():
        sol = rec.solve(A, b, B=B, free_lower=FREE_LOWER)
        qp_objects.add(id(rec.backend._qp))
        newton_steps.append(sol.iterations)
    assert len(qp_objects) == 1
    # a warm frame starts from the previous solution: fewer Newton steps than the cold first
    assert max(newton_steps[1:]) < newton_steps[0]


def test_minmax_reuses_one_highs_model_and_its_basis():
    rec = rc.Recruiter(rc.MinMax(), N, K, M)
    cold_iters, warm_iters = None, []
    for t, (A, B, b) in enumerate(frames()):
        sol = rec.solve(A, b, B=B, free_lower=FREE_LOWER)
        if t == 0:
            cold_iters = sol.solver_iterations
        else:
            warm_iters.append(sol.solver_iterations)
    # One model for all frames and levels: levels change bounds only, and the few hundred
    # coefficients of a new frame are changed in place (no re-pass of the matrix).
    assert rec.backend.matrix_passes == 1
    assert rec.backend.coeff_changes >= (T - 1) * K * N
    assert np.median(warm_iters) < cold_iters


QP_CRITERIA = (rc.Quadratic(), rc.Polynomial(3.0), rc.MinMax(aux=1e-2))


@pytest.mark.parametrize(
    "solver,tol,criteria",
    [
        ("qpsolvers:proxqp", 1e-8, QP_CRITERIA),
        ("proxqp", 1e-8, QP_CRITERIA),
        ("qpsolvers:clarabel", 1e-6, QP_CRITERIA),
        # HiGHS's QP solver cycles on the (degenerate) MinMaxAux QPs: only the others
        ("highs", 1e-8, QP_CRITERIA[:2]),
        ("qpsolvers:highs", 1e-8, QP_CRITERIA[:2]),
        # DAQP needs a strictly convex QP: the zero-cost free variables make p = 2 semidefinite
        ("daqp", 1e-8, QP_CRITERIA[1:]),
        # OSQP (ADMM) reaches its iteration limit on the Newton and MinMaxAux QPs at 1e-10
        ("qpsolvers:osqp", 1e-5, QP_CRITERIA[:1]),
    ],
)
def test_other_qp_solvers_agree(solver, tol, criteria):
    for crit in criteria:
        rec = rc.Recruiter(crit, N, K, M, solver=solver)
        for t, (A, B, b) in enumerate(frames()):
            if t % 4:
                continue
            sol = rec.solve(A, b, B=B, free_lower=FREE_LOWER)
            ref = rc.solve(A, b, crit, B=B, free_lower=FREE_LOWER)
            assert sol.status == "optimal", (solver, crit, sol.message)
            np.testing.assert_allclose(sol.x, ref.x, atol=tol)
        assert rec.backend.name == solver
        if solver.startswith("qpsolvers:"):
            assert isinstance(rec.backend, QpsolversBackend) and not rec.backend.warm


def test_solver_claiming_optimality_wrongly_is_flagged(monkeypatch):
    # A backend that answers every QP with a feasible but non-optimal point (the p = 1 LP
    # vertex) and zero multipliers, claiming "optimal": our own KKT check must catch it.
    import recruitment.recruiter as recruiter_module
    from recruitment.standard import BackendResult

    A, B, b = next(frames())
    vertex = rc.solve(A, b, rc.Linear(), B=B, free_lower=FREE_LOWER)

    class Liar:
        name = "liar"

        def solve(self, qp):
            scale = 1.0 / np.abs(B).max(axis=0)  # the package's free-variable scaling
            z = np.concatenate([vertex.x, vertex.free / scale])
            return BackendResult(
                z, np.zeros(qp.n_eq), np.zeros(qp.n_in), np.zeros(qp.nz), "optimal", 1
            )

        def reset(self):
            pass

    monkeypatch.setattr(recruiter_module, "make_backend", lambda *args, **kwargs: Liar())
    sol = rc.Recruiter(rc.Quadratic(), N, K, M).solve(A, b, B=B, free_lower=FREE_LOWER)
    assert sol.status == "inaccurate" and "KKT" in sol.message
    assert sol.kkt.stationarity > 1e-3
    np.testing.assert_allclose(sol.x, vertex.x)  # the (feasible) point is still returned


@pytest.mark.parametrize("solver", ["qpsolvers:highs", "qpsolvers:clarabel"])
def test_lp_criteria_through_qpsolvers(solver):
    A, B, b = next(frames())
    for crit, tol in ((rc.MinMax(), 1e-6), (rc.Linear(), 1e-6)):
        ref = rc.solve(A, b, crit, B=B, free_lower=FREE_LOWER)
        sol = rc.solve(A, b, crit, B=B, free_lower=FREE_LOWER, solver=solver)
        assert sol.objective == pytest.approx(ref.objective, rel=1e-6)
        if crit == rc.MinMax():
            np.testing.assert_allclose(sol.x, ref.x, atol=tol)
