r"""Interior-point backend for the recruitment QPs: diagonal Hessian, box bounds, k equations.

Why a solver of our own: every polynomial criterion (p = 2 directly, p ≠ 1, 2 through its Newton
models) is ``min ½ Σ h_i z_i² + gᵀz  s.t.  E z = e,  l ≤ z ≤ u`` with a *diagonal* ``h`` and only
k ≈ 40 equations for ≈ 450 variables. A general dense QP solver factors a 450-variable KKT
system (proxsuite: 17-141 iterations of a dense LDLT, 32 ms per frame on the skier); here every
interior-point iteration only forms and factors the k × k normal equations
``E Φ⁻¹ Eᵀ`` (:mod:`recruitment._interior_kernel`, compiled). An active-set method does not
fit: the friction-pyramid columns of the contact (four edges per point, four points per foot)
are linearly dependent and carry no cost, so any basis is degenerate; an interior point does
not care, it converges to the centre of the optimal face of those forces.

After the interior point, the active set is read off (a bound is active where its slack is
below its multiplier, Tapia's indicator) and the exact KKT point on it is solved for
(:func:`recruitment._interior_kernel.polish`): an interior point approaches a degenerate bound
(activation 0 with multiplier 0) only like √μ, ~1e-6 at μ = 1e-12. The dependent zero-cost
columns make that KKT system singular but consistent; the correction from the interior point
is found by regularized iterative refinement, which leaves the null space (the non-unique edge
forces) alone; the activations, strictly convex, are unique. The polished point is kept only if
it is within 1e-12 of its bounds, meets the equations to 1e-10 (relative) and its bound
multipliers have the right signs; then it is an exact KKT point of the whole QP. Power terms
(``Σ c |z|^p``, the polynomial criteria without Newton QPs) enter the same iteration, and the
polish then runs Newton's method on the active set.

Infeasible frames (muscles too weak) make the iterates diverge; the solver stops at
``|y| > 1e12`` or the iteration limit and reports "infeasible" / "max_iter" within a few
milliseconds, and the Recruiter's phase-1 LP then decides.

Only problems without general inequality rows (``n_in = 0``) are accepted: MinMaxAux (its
``w_i a_i ≤ β`` rows) stays with proxsuite.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .standard import BackendResult, StandardQP

__all__ = ["InteriorPointBackend"]

_STATUS = {0: "optimal", 1: "max_iter", 2: "infeasible", 3: "error"}


class InteriorPointBackend:
    """Compiled Mehrotra interior point + active-set polish for QPs with ``n_in = 0``.

    Options (``solver_options``): ``polish_mu`` (1e-8: mean complementarity, relative, from
    which every iterate's active set is tried by the polish), ``tol`` (1e-12: relative primal,
    dual and complementarity tolerance at which an unpolished run stops), ``max_iter`` (60).

    Warm start (``warm_active_set``, True by default; a Recruiter sets it from its own
    ``warm_start``): an interior point gains little from a starting point, but the active set
    of the previous call (frame) is a good guess for this one. Before any interior-point
    iteration that guess and the previous solution go to the polish; if it finds the exact
    KKT point of *this* problem (its acceptance test is the full KKT conditions, so a wrong
    guess cannot pass), the call costs one active-set solve (``iterations = 0``, counted in
    ``warm_hits``); otherwise the interior point runs as usual.
    """

    name = "interior"
    polishes = True  # results are exact KKT points already; callers skip their own polish

    def __init__(self, options: Mapping[str, Any] | None = None) -> None:
        opts = {"tol": 1e-12, "polish_mu": 1e-8, "max_iter": 60}
        unknown = set(options or {}) - set(opts)
        if unknown:
            raise ValueError(
                f"unknown interior-point option(s) {sorted(unknown)}; valid: {sorted(opts)}"
            )
        opts.update(options or {})
        self.tol = float(opts["tol"])
        self.max_iter = int(opts["max_iter"])
        self.polish_mu = float(opts["polish_mu"])
        self._trace = np.zeros((0, 4))
        self.warm_active_set = True
        # (at_l, at_u, z, y) of the last solution, full length, or None
        self._guess: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self.warm_hits = 0  # statistics: calls solved by the previous active set alone

    def trace(self, qp: StandardQP) -> np.ndarray:
        """Per-iteration primal/dual residual, μ and step of solving ``qp`` cold (diagnostics)."""
        self._trace = np.full((self.max_iter, 4), np.nan)
        guess, self._guess = self._guess, None
        try:
            self.solve(qp)
            return self._trace
        finally:
            self._trace = np.zeros((0, 4))
            self._guess = guess

    def reset(self) -> None:
        self._guess = None

    def solve(self, qp: StandardQP) -> BackendResult:
        return self.solve_separable(qp, np.zeros(qp.nz), 2.0)

    def solve_separable(self, qp: StandardQP, c: np.ndarray, power: float) -> BackendResult:
        """``qp`` with ``Σ c_i |z_i|^power`` added to its objective (``c ≥ 0``, power > 1).

        The polynomial criteria in one interior-point run instead of a sequence of Newton QPs
        (:func:`recruitment.polynomial.solve_power`). Multipliers in the convention of
        :mod:`recruitment.standard` with the gradient of the whole objective.
        """
        if qp.n_in:
            raise ValueError(
                "the interior-point backend solves QPs without inequality rows (n_in = 0); "
                "use solver='proxsuite' for this criterion"
            )
        from ._interior_kernel import csc, interior_point, polish

        fixed = qp.l == qp.u
        act = np.flatnonzero(~fixed)
        ptr, rows, vals = csc(np.ascontiguousarray(qp.E.T[act]))
        e = np.ascontiguousarray(qp.e - qp.E[:, fixed] @ qp.l[fixed])
        h, g, cc = qp.h[act], qp.g[act], np.ascontiguousarray(c[act], dtype=float)
        lo, up = qp.l[act], qp.u[act]
        na = act.size
        z, zl, zu, y = np.empty(na), np.empty(na), np.empty(na), np.empty(qp.n_eq)
        zp, yp, grad = np.empty(na), np.empty(qp.n_eq), np.empty(na)
        at_l, at_u = np.zeros(na, dtype=bool), np.zeros(na, dtype=bool)
        guess = self._guess if self.warm_active_set else None
        polished = False
        if guess is not None and guess[2].size == qp.nz and guess[3].size == qp.n_eq:
            at_l[:] = guess[0][act] & np.isfinite(lo)
            at_u[:] = guess[1][act] & np.isfinite(up) & ~at_l
            z0 = np.clip(guess[2][act], lo, up)
            polished = polish(h, g, cc, float(power), ptr, rows, vals, e, lo, up, z0,
                              guess[3].copy(), at_l, at_u, zp, yp, grad)
        if polished:
            code, iters = 0, 0
            self.warm_hits += 1
        else:
            code, iters, polished = interior_point(
                h, g, cc, float(power), ptr, rows, vals, e, lo, up, self.tol, self.polish_mu,
                self.max_iter, z, y, zl, zu, self._trace, zp, yp, grad, at_l, at_u)
        status = _STATUS[int(code)]
        zfull = qp.l.copy()
        nu = np.zeros(qp.nz)
        if polished:
            zfull[act] = zp
            nu[act] = np.where(at_l | at_u, -grad, 0.0)
        else:
            zfull[act], yp = z, y
            nu[act] = zu - zl
        # fixed variables (l = u): their multiplier closes stationarity exactly
        f = np.flatnonzero(fixed)
        zf = zfull[f]
        gf = qp.h[f] * zf + qp.g[f] + c[f] * power * np.sign(zf) * np.abs(zf) ** (power - 1.0)
        nu[f] = -(gf - qp.E[:, f].T @ yp)
        if polished:
            gl_, gu_ = np.zeros(qp.nz, dtype=bool), np.zeros(qp.nz, dtype=bool)
            gl_[act], gu_[act] = at_l, at_u
            self._guess = (gl_, gu_, zfull.copy(), yp.copy())
        else:
            self._guess = None
        return BackendResult(zfull, -yp, np.zeros(0), nu, status, int(iters))
