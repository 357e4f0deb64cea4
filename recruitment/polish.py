"""Active-set polishing of a QP solution (the idea of OSQP's "polish" step).

Why: first-order and interior-point QP solvers stop at a tolerance on the residuals; where the
problem is ill-conditioned (MinMaxAux with a small ε, nearly degenerate active sets) a dual
residual of 1e-11 still leaves activations uncertain by ~1e-6. Given the solver's guess of the
active set, the exact solution is one linear (KKT) solve away:

    minimize ½ zᵀ diag(h) z + gᵀz   s.t.  E z = e,  G_A z = bound_A,  z_B = bound_B,

with A the active rows and B the active bounds. The polished point is accepted only if it is
feasible (all rows and bounds to 1e-10 in the scaled problem) and its multipliers have the
right signs (to a small tolerance) -- then it is an exact KKT point of the full problem;
otherwise the solver's point is kept.
"""

from __future__ import annotations

import numpy as np

from .standard import BackendResult, StandardQP

__all__ = ["polish"]

_ACTIVE = 1e-7  # distance to a bound / row side under which the constraint is a candidate
_FEAS = 1e-10  # feasibility required from the polished point (scaled problem)


def polish(qp: StandardQP, res: BackendResult) -> BackendResult:
    """Return ``res`` with an exact KKT point on its active set, or ``res`` unchanged."""
    if res.status != "optimal" or qp.is_lp:
        return res
    z = np.clip(res.z, qp.l, qp.u)
    scale = max(
        1.0,
        float(np.max(np.abs(res.nu), initial=0.0)),
        float(np.max(np.abs(res.y_in), initial=0.0)),
    )
    sign_tol = 1e-9 * scale
    # Active bounds: close to the bound and a multiplier that does not push away from it.
    at_l = np.isfinite(qp.l) & (z - qp.l <= _ACTIVE) & (res.nu <= sign_tol)
    at_u = np.isfinite(qp.u) & (qp.u - z <= _ACTIVE) & (res.nu >= -sign_tol) & ~at_l
    Gz = qp.G @ z if qp.n_in else np.zeros(0)
    row_l = np.isfinite(qp.gl) & (Gz - qp.gl <= _ACTIVE) & (res.y_in <= sign_tol)
    row_u = np.isfinite(qp.gu) & (qp.gu - Gz <= _ACTIVE) & (res.y_in >= -sign_tol) & ~row_l
    fixed = at_l | at_u
    zb = np.where(at_l, qp.l, np.where(at_u, qp.u, 0.0))
    free = ~fixed
    rows = row_l | row_u
    C = np.vstack([qp.E, qp.G[rows]]) if qp.n_in else qp.E
    d = np.concatenate([qp.e, np.where(row_l, qp.gl, qp.gu)[rows]]) if qp.n_in else qp.e
    rhs_c = d - C[:, fixed] @ zb[fixed]
    # KKT system [[diag(h_F), C_Fᵀ], [C_F, 0]] (z_F, ν) = (−g_F, rhs_c), reduced by eliminating
    # the free variables with positive curvature (diagonal): what is left has one unknown per
    # active row plus one per zero-curvature variable (e.g. 100 + 24 instead of 600).
    hf = qp.h[free]
    pos = hf > 0.0
    Cf = C[:, free]
    CP, CZ = Cf[:, pos], Cf[:, ~pos]
    rP, rZ = -qp.g[free][pos], -qp.g[free][~pos]
    inv = 1.0 / hf[pos]
    S = (CP * inv) @ CP.T
    nc, nzero = C.shape[0], int(CZ.shape[1])
    K = np.zeros((nc + nzero, nc + nzero))
    K[:nc, :nc] = -S
    K[:nc, nc:] = CZ
    K[nc:, :nc] = CZ.T
    rhs = np.concatenate([rhs_c - CP @ (inv * rP), rZ])
    try:
        sol = np.linalg.solve(K, rhs)
    except np.linalg.LinAlgError:
        return res
    if not np.all(np.isfinite(sol)):
        return res
    mult = sol[:nc]
    zf = np.empty(hf.size)
    zf[pos] = inv * (rP - CP.T @ mult)
    zf[~pos] = sol[nc:]
    # The reduced solve must solve the full system (a singular K would not).
    if np.max(np.abs(Cf @ zf - rhs_c), initial=0.0) > _FEAS:
        return res
    zp = zb.copy()
    zp[free] = zf
    y = mult[: qp.n_eq]
    y_in = np.zeros(qp.n_in)
    y_in[rows] = mult[qp.n_eq :]
    r = qp.h * zp + qp.g + qp.E.T @ y + (qp.G.T @ y_in if qp.n_in else 0.0)
    if np.max(np.abs(r[free]), initial=0.0) > 1e-9 * max(1.0, float(np.max(np.abs(qp.g)))):
        return res  # stationarity of the free variables failed: singular reduced system
    nu = np.where(fixed, -r, 0.0)
    # Feasibility and multiplier signs.
    if np.any(zp < qp.l - _FEAS) or np.any(zp > qp.u + _FEAS):
        return res
    if qp.n_in:
        Gp = qp.G @ zp
        if np.any(Gp < qp.gl - _FEAS) or np.any(Gp > qp.gu + _FEAS):
            return res
        if np.any(y_in[row_l] > sign_tol) or np.any(y_in[row_u] < -sign_tol):
            return res
    if np.any(nu[at_l] > sign_tol) or np.any(nu[at_u] < -sign_tol):
        return res
    return BackendResult(np.clip(zp, qp.l, qp.u), y, y_in, nu, res.status, res.iterations)
