r"""Compiled Mehrotra predictor-corrector interior point, and its active-set polish.

Solves (see :mod:`recruitment.interior` for the why)::

    minimize Σ ½ h_i z_i² + g_i z_i + c_i |z_i|^p   s.t.  E z = e,  l ≤ z ≤ u
                                                   (h, c ≥ 0; c = 0 is the QP)

with no fixed variables (``l < u``; the caller removes them). Multipliers: ``y`` of ``E z = e``
in the convention ``h∘z + g − Eᵀy − zl + zu = 0``, ``zl, zu ≥ 0`` of the finite lower / upper
bounds, slacks ``sl = z − l``, ``su = u − z``.

One Newton step on the perturbed KKT conditions (``sl∘zl = su∘zu = σμ``) reduces, with
``Φ = h + zl/sl + zu/su`` (diagonal), to the k × k normal equations ``E Φ⁻¹ Eᵀ Δy = r``.
Variables with ``Φ = 0`` -- zero curvature and no finite bound, e.g. the pole-hinge drivers --
have no Φ⁻¹; they stay in the system as an augmented block::

    [ E_P Φ_P⁻¹ E_Pᵀ   E_Z ] [Δy  ]   [ r_p − E_P Φ_P⁻¹ ρ_P ]
    [ E_Zᵀ              0  ] [Δz_Z] = [ −ρ_Z                ]

(symmetric indefinite; ``E_P Φ_P⁻¹ E_Pᵀ`` alone is singular in rows that only a driver
enters, so it is factored in augmented form, :func:`_factor`, and each solve is refined
iteratively). Two solves per iteration with the same factors: predictor and corrector
(Mehrotra 1992); μ is kept from running ahead of the residuals. ``E`` is used
column-sparse: a muscle element crosses a few joints, so its column has a handful of
nonzeros and ``E Φ⁻¹ Eᵀ`` is a sum of small outer products (≈ 20 000 flops on the skier
instead of 700 000 dense). Starting point: the least-norm solution of ``E z = e`` from the
box centres, pushed into the interior. A power term (``c ≠ 0``) enters through the gradient
and curvature at the iterate (primal-dual Newton on a separable convex objective). Once μ is
small, each iterate's active set goes to :func:`polish`, which returns the exact KKT point of
the whole problem or fails; its success ends the run.
"""

from __future__ import annotations

import numpy as np
from numba import njit

OPTIMAL, MAX_ITER, DIVERGED, SINGULAR = 0, 1, 2, 3

_STEP = 0.995  # fraction to the boundary
_DIVERGE = 1e12  # |y| or |z| beyond this (scaled problem) means no finite optimum is near
_REG = 1e-12  # relative regularization of E Eᵀ in the starting point only


@njit(cache=True, error_model="numpy")
def csc(ET):
    """Column-compressed ``E`` from its transpose (C-contiguous, one row per column of E).

    Row indices come out ascending within each column (``_normal`` relies on it).
    """
    nz, k = ET.shape
    ptr = np.zeros(nz + 1, dtype=np.int64)
    for j in range(nz):
        c = 0
        for r in range(k):
            if ET[j, r] != 0.0:
                c += 1
        ptr[j + 1] = ptr[j] + c
    rows = np.empty(ptr[nz], dtype=np.int64)
    vals = np.empty(ptr[nz])
    for j in range(nz):
        p = ptr[j]
        for r in range(k):
            v = ET[j, r]
            if v != 0.0:
                rows[p] = r
                vals[p] = v
                p += 1
    return ptr, rows, vals


@njit(cache=True, error_model="numpy")
def _lu(A, piv):
    """In-place LU with partial pivoting; False if a pivot is zero or not finite."""
    n = A.shape[0]
    for c in range(n):
        p = c
        best = abs(A[c, c])
        for r in range(c + 1, n):
            v = abs(A[r, c])
            if v > best:
                best, p = v, r
        if not best > 0.0 or not np.isfinite(best):
            return False
        piv[c] = p
        if p != c:
            for q in range(n):
                A[c, q], A[p, q] = A[p, q], A[c, q]
        inv = 1.0 / A[c, c]
        for r in range(c + 1, n):
            f = A[r, c] * inv
            A[r, c] = f
            if f != 0.0:
                for q in range(c + 1, n):
                    A[r, q] -= f * A[c, q]
    return True


@njit(cache=True, error_model="numpy")
def _lu_solve(A, piv, b):
    n = A.shape[0]
    x = b.copy()
    for c in range(n):
        p = piv[c]
        if p != c:
            x[c], x[p] = x[p], x[c]
    for r in range(n):
        s = x[r]
        for q in range(r):
            s -= A[r, q] * x[q]
        x[r] = s
    for r in range(n - 1, -1, -1):
        s = x[r]
        for q in range(r + 1, n):
            s -= A[r, q] * x[q]
        x[r] = s / A[r, r]
    return x


@njit(cache=True, error_model="numpy")
def _factor(K, k, nZ, L, X, M, pivM):
    """Factor the Newton matrix ``[[S, B], [Bᵀ, 0]]`` (S = K[:k,:k], B = K[:k, k:]).

    Augmented form: ``S_γ = S + γBBᵀ + δI`` is positive definite (a row without any
    positive-curvature column, e.g. a pole hinge, is covered by its driver's column in B), so
    it has a Cholesky factor L; then ``X = S_γ⁻¹B`` and the small ``M = BᵀX`` (LU). About
    four times cheaper than a pivoted LU of the whole matrix. ``γ`` scales BBᵀ to S; ``δ`` =
    1e-30·max diag only guards all-zero rows (0 = 0 equations; larger values hid the
    rows whose columns all sit at bounds and stalled the primal residual). Returns
    ``(ok, γ)``; ok is False if S_γ is not numerically positive definite.
    """
    dmax = 0.0
    for r in range(k):
        dmax = max(dmax, K[r, r])
    bmax = 0.0
    for r in range(k):
        for q in range(nZ):
            bmax = max(bmax, abs(K[r, k + q]))
    gamma = max(dmax, 1.0) / max(bmax * bmax, 1e-300) if nZ else 0.0
    delta = 1e-30 * max(dmax, 1.0)
    for r in range(k):
        for q in range(r + 1):
            v = K[r, q]
            for j in range(nZ):
                v += gamma * K[r, k + j] * K[q, k + j]
            L[r, q] = v
        L[r, r] += delta
    # Cholesky, lower, in place
    for j in range(k):
        v = L[j, j]
        for q in range(j):
            v -= L[j, q] * L[j, q]
        if not v > 0.0 or not np.isfinite(v):
            return False, gamma
        d = np.sqrt(v)
        L[j, j] = d
        for r in range(j + 1, k):
            v = L[r, j]
            for q in range(j):
                v -= L[r, q] * L[j, q]
            L[r, j] = v / d
    for j in range(nZ):
        X[:, j] = _chol_solve(L, K[:k, k + j].copy())
    for a in range(nZ):
        for b in range(nZ):
            v = 0.0
            for r in range(k):
                v += K[r, k + a] * X[r, b]
            M[a, b] = v
    return (_lu(M, pivM) if nZ else True), gamma


@njit(cache=True, error_model="numpy")
def _chol_solve(L, b):
    k = b.size
    x = b
    for r in range(k):
        v = x[r]
        for q in range(r):
            v -= L[r, q] * x[q]
        x[r] = v / L[r, r]
    for r in range(k - 1, -1, -1):
        v = x[r]
        for q in range(r + 1, k):
            v -= L[q, r] * x[q]
        x[r] = v / L[r, r]
    return x


@njit(cache=True, error_model="numpy")
def _solve_factored(K, k, nZ, L, X, M, pivM, gamma, rhs):
    """Solve with :func:`_factor`'s factors and γ: ``x = S_γ⁻¹(f + γBg) − Xw``,
    ``Mw = Bᵀt − g``."""
    f = rhs[:k].copy()
    for r in range(k):
        for j in range(nZ):
            f[r] += gamma * K[r, k + j] * rhs[k + j]
    t = _chol_solve(L, f)
    out = np.empty(k + nZ)
    if nZ:
        bt = np.empty(nZ)
        for j in range(nZ):
            v = -rhs[k + j]
            for r in range(k):
                v += K[r, k + j] * t[r]
            bt[j] = v
        w = _lu_solve(M, pivM, bt)
        for r in range(k):
            v = t[r]
            for j in range(nZ):
                v -= X[r, j] * w[j]
            out[r] = v
        out[k:] = w
    else:
        out[:k] = t
    return out


@njit(cache=True, error_model="numpy")
def _matvec(ptr, rows, vals, x, k):
    out = np.empty(k)
    _matvec_into(ptr, rows, vals, x, out)
    return out


@njit(cache=True, error_model="numpy")
def _rmatvec(ptr, rows, vals, y):
    out = np.empty(ptr.size - 1)
    _rmatvec_into(ptr, rows, vals, y, out)
    return out


@njit(cache=True, error_model="numpy")
def _normal(ptr, rows, vals, d, use, K):
    """``K[:k, :k] = Σ_{use_j} d_j E_j E_jᵀ`` (lower triangle accumulated, then mirrored)."""
    k = K.shape[0]
    for r in range(k):
        for c in range(r + 1):
            K[r, c] = 0.0
    for j in range(ptr.size - 1):
        if not use[j]:
            continue
        dj = d[j]
        for p in range(ptr[j], ptr[j + 1]):
            rp, vp = rows[p], vals[p] * dj
            for q in range(ptr[j], p + 1):  # rows ascending: rows[q] <= rp
                K[rp, rows[q]] += vp * vals[q]
    for r in range(k):
        for c in range(r):
            K[c, r] = K[r, c]


@njit(cache=True, error_model="numpy")
def _grad_hess(h, g, c, p, z, grad, hess):
    """Gradient and curvature of ``½ h z² + g z + c |z|^p`` (elementwise, ``c ≥ 0``, p > 1).

    At ``z = 0`` with ``p < 2`` the curvature is infinite; 1e300 stands for it (the variable is
    then frozen in the Newton step, as the barrier would have it).
    """
    for i in range(z.size):
        gi = h[i] * z[i] + g[i]
        hi = h[i]
        if c[i] > 0.0:
            a = abs(z[i])
            sgn = 1.0 if z[i] >= 0.0 else -1.0
            gi += c[i] * p * sgn * a ** (p - 1.0)
            if a > 0.0 or p >= 2.0:
                hi += min(c[i] * p * (p - 1.0) * a ** (p - 2.0), 1e300)
            else:
                hi = 1e300
        grad[i] = gi
        hess[i] = hi


@njit(cache=True, error_model="numpy")
def _pairs(ptr, rows, vals, use, n):
    """The products ``E_rj E_qj`` (r ≥ q) of the columns ``use``, with their place in a
    (n × n) matrix; ``start[j]:start[j+1]`` are column j's. ``E diag(d) Eᵀ`` is then one
    streaming pass (:func:`_normal_pairs`), 1.5 times faster than walking the columns."""
    nz = ptr.size - 1
    start = np.zeros(nz + 1, dtype=np.int64)
    for j in range(nz):
        m = ptr[j + 1] - ptr[j] if use[j] else 0
        start[j + 1] = start[j] + m * (m + 1) // 2
    flat = np.empty(start[nz], dtype=np.int32)
    prod = np.empty(start[nz])
    t = 0
    for j in range(nz):
        if not use[j]:
            continue
        for p in range(ptr[j], ptr[j + 1]):
            for q in range(ptr[j], p + 1):
                flat[t] = rows[p] * n + rows[q]
                prod[t] = vals[p] * vals[q]
                t += 1
    return flat, prod, start


@njit(cache=True, error_model="numpy")
def _normal_pairs(flat, prod, start, d, K, k):
    """``K[:k, :k] = E diag(d) Eᵀ`` from :func:`_pairs` (lower triangle, then mirrored)."""
    n = K.shape[0]
    Kf = K.reshape(n * n)
    for r in range(k):
        for q in range(r + 1):
            Kf[r * n + q] = 0.0
    for j in range(start.size - 1):
        dj = d[j]
        for t in range(start[j], start[j + 1]):
            Kf[flat[t]] += dj * prod[t]
    for r in range(k):
        for q in range(r):
            K[q, r] = K[r, q]


@njit(cache=True, error_model="numpy")
def _matvec_into(ptr, rows, vals, x, out):
    out[:] = 0.0
    for j in range(ptr.size - 1):
        xj = x[j]
        for p in range(ptr[j], ptr[j + 1]):
            out[rows[p]] += vals[p] * xj


@njit(cache=True, error_model="numpy")
def _rmatvec_into(ptr, rows, vals, y, out):
    for j in range(ptr.size - 1):
        s = 0.0
        for p in range(ptr[j], ptr[j + 1]):
            s += vals[p] * y[rows[p]]
        out[j] = s


@njit(cache=True, error_model="numpy")
def _max_step(v, dv, mask, sign):
    """Largest ``a ≤ 1`` with ``v + a·sign·dv ≥ 0`` on ``mask`` (divides only on a new min)."""
    a = 1.0
    for i in range(v.size):
        d = sign * dv[i]
        if mask[i] and d < 0.0 and v[i] < -a * d:
            a = -v[i] / d
    return a


@njit(cache=True, error_model="numpy")
def interior_point(h, g, c, pw, ptr, rows, vals, e, l, u, tol, polish_mu, max_iter, z, y, zl,
                   zu, trace, out_z, out_y, out_grad, at_l, at_u):
    """Interior point, polished; returns ``(status, iterations, polished)``.

    Objective ``Σ ½ h_i z_i² + g_i z_i + c_i |z_i|^p`` (``c = 0``: the QP of the module
    docstring); a power term only changes the gradient and the curvature in Φ, evaluated at
    the iterate (a primal-dual Newton method for a separable convex objective).

    ``z, y, zl, zu`` receive the interior-point iterate. Once ``μ ≤ polish_mu·scale`` every
    iterate's active set (Tapia's indicator: slack below multiplier) is handed to
    :func:`polish`; the first success ends the run (``polished``: ``out_z, out_y, out_grad``
    and ``at_l, at_u`` hold the exact KKT point). Otherwise the run ends at the tolerances
    below with the unpolished iterate.

    ``trace`` (max_iter, 4) receives per iteration the primal and dual residuals, μ and the
    step length (diagnostics; pass a (0, 4) array to skip).

    Stops when the primal residual is below ``tol·max(1, ‖e‖∞)``, the dual residual below
    ``tol·max(1, ‖g‖∞, ‖h‖∞)`` and the mean complementarity below ``tol·max(1, ‖g‖∞, ‖h‖∞)``,
    or with residuals up to 1e3 times those once μ is 1e3 times below its tolerance.
    """
    k, nz = e.size, h.size
    hl = np.isfinite(l)
    hu = np.isfinite(u)
    zmask = (h <= 0.0) & (c <= 0.0) & ~hl & ~hu
    flat, prod, pstart = _pairs(ptr, rows, vals, ~zmask, k + int(np.sum(zmask)))
    ety = np.zeros(nz)
    ez = np.zeros(k)
    rd = np.zeros(nz)
    rp = np.zeros(k)
    tmp = np.zeros(nz)
    last_l = np.zeros(nz, dtype=np.bool_)
    last_u = np.zeros(nz, dtype=np.bool_)
    tried = False
    grad = np.zeros(nz)
    hess = np.zeros(nz)
    zidx = np.flatnonzero(zmask)
    nZ = zidx.size
    nb = 0
    for i in range(nz):
        nb += int(hl[i]) + int(hu[i])
    scale_e = 1.0
    for r in range(k):
        scale_e = max(scale_e, abs(e[r]))
    scale_g = 1.0
    for i in range(nz):
        scale_g = max(scale_g, abs(g[i]), h[i], c[i] * pw)
    tp = tol * scale_e
    td = tol * scale_g
    K = np.zeros((k + nZ, k + nZ))
    Lf = np.zeros((k, k))
    Xf = np.zeros((k, nZ))
    Mf = np.zeros((nZ, nZ))
    pivM = np.zeros(nZ, dtype=np.int64)
    res_k = np.zeros(k + nZ)
    # --- starting point: least-norm correction of the box centres, then into the interior
    ctr = np.zeros(nz)
    for i in range(nz):
        if hl[i] and hu[i]:
            ctr[i] = 0.5 * (l[i] + u[i])
        elif hl[i]:
            ctr[i] = l[i]
        elif hu[i]:
            ctr[i] = u[i]
    ones = np.ones(nz)
    alluse = np.ones(nz, dtype=np.bool_)
    S0 = np.zeros((k, k))
    _normal(ptr, rows, vals, ones, alluse, S0)
    tr = 0.0
    for r in range(k):
        tr += S0[r, r]
    for r in range(k):
        S0[r, r] += _REG * max(tr / max(k, 1), 1e-300)
    piv0 = np.zeros(k, dtype=np.int64)
    if not _lu(S0, piv0):
        return SINGULAR, 0, False
    t = _lu_solve(S0, piv0, e - _matvec(ptr, rows, vals, ctr, k))
    z[:] = ctr + _rmatvec(ptr, rows, vals, t)
    big = 0.0
    for i in range(nz):
        if hl[i] and hu[i]:
            wdt = u[i] - l[i]
            z[i] = min(max(z[i], l[i] + 0.1 * wdt), u[i] - 0.1 * wdt)
        elif hl[i] or hu[i]:
            big = max(big, abs(z[i]))
    shift = max(1.0, 0.1 * big)
    for i in range(nz):
        if hl[i] and not hu[i]:
            z[i] = max(z[i], l[i]) + shift
        elif hu[i] and not hl[i]:
            z[i] = min(z[i], u[i]) - shift
    mu0 = 0.0
    _grad_hess(h, g, c, pw, z, grad, hess)
    for i in range(nz):
        mu0 += abs(grad[i])
    mu0 = 0.1 * (1.0 + mu0 / max(nz, 1))
    for i in range(nz):
        zl[i] = mu0 / (z[i] - l[i]) if hl[i] else 0.0
        zu[i] = mu0 / (u[i] - z[i]) if hu[i] else 0.0
    y[:] = 0.0
    # --- iterations
    sl = np.ones(nz)
    su = np.ones(nz)
    isl = np.ones(nz)
    isu = np.ones(nz)
    rhs = np.empty(k + nZ)
    dz = np.zeros(nz)
    dy = np.zeros(k)
    dzl = np.zeros(nz)
    dzu = np.zeros(nz)
    rz = np.zeros(nz)
    rl = np.zeros(nz)
    ru = np.zeros(nz)
    phiinv = np.zeros(nz)
    it = 0
    status = MAX_ITER
    while it < max_iter:
        for i in range(nz):
            sl[i] = z[i] - l[i] if hl[i] else 1.0
            su[i] = u[i] - z[i] if hu[i] else 1.0
            isl[i] = 1.0 / sl[i]  # the reciprocals once, products below
            isu[i] = 1.0 / su[i]
        _grad_hess(h, g, c, pw, z, grad, hess)
        _rmatvec_into(ptr, rows, vals, y, ety)
        _matvec_into(ptr, rows, vals, z, ez)
        for i in range(nz):
            rd[i] = grad[i] - ety[i] - zl[i] + zu[i]
        for r in range(k):
            rp[r] = e[r] - ez[r]
        mu = 0.0
        for i in range(nz):
            if hl[i]:
                mu += sl[i] * zl[i]
            if hu[i]:
                mu += su[i] * zu[i]
        mu = mu / max(nb, 1)
        if it < trace.shape[0]:
            trace[it, 0] = np.max(np.abs(rp))
            trace[it, 1] = np.max(np.abs(rd))
            trace[it, 2] = mu
        if mu <= polish_mu * scale_g:
            same = tried
            for i in range(nz):
                al = hl[i] and sl[i] < zl[i]
                au = hu[i] and su[i] < zu[i] and not al
                if al != last_l[i] or au != last_u[i]:
                    same = False
                last_l[i], last_u[i] = al, au
            # a guess that failed once fails again (the polish starts from it, not from z)
            if not same:
                tried = True
                at_l[:] = last_l
                at_u[:] = last_u
                if polish(h, g, c, pw, ptr, rows, vals, e, l, u, z, y, at_l, at_u, out_z, out_y,
                          out_grad):
                    return OPTIMAL, it, True
        pr, du = np.max(np.abs(rp)), np.max(np.abs(rd))
        # converged; or μ at round-off while ill-conditioning (curvatures spread over 1e8)
        # keeps the residuals a little above tol: the caller's KKT check decides
        if (pr <= tp and du <= td and mu <= td) or (
                mu <= 1e-3 * td and pr <= 1e3 * tp and du <= 1e3 * td):
            status = OPTIMAL
            break
        if np.max(np.abs(y)) > _DIVERGE * scale_g or np.max(np.abs(z)) > _DIVERGE * scale_e:
            status = DIVERGED
            break
        for i in range(nz):
            if zmask[i]:
                continue
            phi = hess[i]
            if hl[i]:
                phi += zl[i] * isl[i]
            if hu[i]:
                phi += zu[i] * isu[i]
            if not phi > 0.0:
                return SINGULAR, it, False
            phiinv[i] = 1.0 / phi
        _normal_pairs(flat, prod, pstart, phiinv, K, k)
        for jj in range(nZ):
            j = zidx[jj]
            for r in range(k):
                K[r, k + jj] = 0.0
                K[k + jj, r] = 0.0
            for p in range(ptr[j], ptr[j + 1]):
                K[rows[p], k + jj] = vals[p]
                K[k + jj, rows[p]] = vals[p]
            for q in range(nZ):
                K[k + jj, k + q] = 0.0
        factored, gamma = _factor(K, k, nZ, Lf, Xf, Mf, pivM)
        if not factored:
            return SINGULAR, it, False
        for corrector in range(2):
            if corrector == 0:
                for i in range(nz):
                    rl[i] = -sl[i] * zl[i] if hl[i] else 0.0
                    ru[i] = -su[i] * zu[i] if hu[i] else 0.0
            else:
                # σ from the affine step (Mehrotra's heuristic)
                ap = min(_max_step(sl, dz, hl, 1.0), _max_step(su, dz, hu, -1.0))
                ad = min(_max_step(zl, dzl, hl, 1.0), _max_step(zu, dzu, hu, 1.0))
                a = min(ap, ad)
                mu_aff = 0.0
                for i in range(nz):
                    if hl[i]:
                        mu_aff += (sl[i] + a * dz[i]) * (zl[i] + a * dzl[i])
                    if hu[i]:
                        mu_aff += (su[i] - a * dz[i]) * (zu[i] + a * dzu[i])
                mu_aff /= max(nb, 1)
                sigma = (mu_aff / mu) ** 3 if mu > 0.0 else 0.0
                # μ must not run far ahead of the residuals: at μ ~ 1e-19 with a residual
                # left (ill-conditioned Newton models of p = 3: primal 3e-6; a power term's
                # dual residual, p = 5: 1e-4) the iterates are stuck to their bounds
                target = max(sigma * mu, 0.1 * min(mu, max(pr / scale_e, du / scale_g)))
                for i in range(nz):
                    rl[i] = target - sl[i] * zl[i] - dz[i] * dzl[i] if hl[i] else 0.0
                    ru[i] = target - su[i] * zu[i] + dz[i] * dzu[i] if hu[i] else 0.0
            for i in range(nz):
                v = -rd[i]
                if hl[i]:
                    v += rl[i] * isl[i]
                if hu[i]:
                    v -= ru[i] * isu[i]
                rz[i] = v
            for i in range(nz):
                tmp[i] = 0.0 if zmask[i] else phiinv[i] * rz[i]
            _matvec_into(ptr, rows, vals, tmp, ez)
            for r in range(k):
                rhs[r] = rp[r] - ez[r]
            for jj in range(nZ):
                rhs[k + jj] = -rz[zidx[jj]]
            sol = _solve_factored(K, k, nZ, Lf, Xf, Mf, pivM, gamma, rhs)
            if not np.all(np.isfinite(sol)):
                return SINGULAR, it, False
            dy[:] = sol[:k]
            for refine in range(3):
                _rmatvec_into(ptr, rows, vals, dy, ety)
                for i in range(nz):
                    dz[i] = phiinv[i] * (rz[i] + ety[i]) if not zmask[i] else 0.0
                for jj in range(nZ):
                    dz[zidx[jj]] = sol[k + jj]
                if refine == 2:
                    break
                # Iterative refinement: with curvatures spread over 1e8 (Newton models of
                # powers) the factored matrix is ill-conditioned and E·dz missed r_p by
                # 1e-5, which stalled the primal residual; residual of both block rows
                _matvec_into(ptr, rows, vals, dz, ez)
                worst = 0.0
                for r in range(k):
                    res_k[r] = rp[r] - ez[r]
                    worst = max(worst, abs(res_k[r]))
                for jj in range(nZ):
                    res_k[k + jj] = -rz[zidx[jj]] - ety[zidx[jj]]
                    worst = max(worst, abs(res_k[k + jj]))
                if worst <= 1e-13 * scale_e:
                    break
                corr = _solve_factored(K, k, nZ, Lf, Xf, Mf, pivM, gamma, res_k)
                for r in range(k + nZ):
                    sol[r] += corr[r]
                dy[:] = sol[:k]
            for i in range(nz):
                dzl[i] = (rl[i] - zl[i] * dz[i]) * isl[i] if hl[i] else 0.0
                dzu[i] = (ru[i] + zu[i] * dz[i]) * isu[i] if hu[i] else 0.0
        ap = min(_max_step(sl, dz, hl, 1.0), _max_step(su, dz, hu, -1.0))
        ad = min(_max_step(zl, dzl, hl, 1.0), _max_step(zu, dzu, hu, 1.0))
        # one step length for primal and dual: the dual residual of a QP couples both
        a = min(1.0, _STEP * min(ap, ad))
        if it < trace.shape[0]:
            trace[it, 3] = a
        z += a * dz
        y += a * dy
        zl += a * dzl
        zu += a * dzu
        it += 1
    return status, it, False


@njit(cache=True, error_model="numpy")
def _kkt_on(h, g, ptr, rows, vals, e, l, u, z, y, at_l, at_u, out_z, out_y, out_grad):
    """Solve the KKT system with the bounds ``at_l``/``at_u`` active; False if it fails.

    Unknowns: ``y`` and the free zero-curvature variables ``Z``; free variables with ``h > 0``
    are eliminated (``z_F = (E_Fᵀy − g_F)/h_F``). With dependent zero-cost columns (contact
    edges) the system is singular but consistent: it is solved for the correction from
    ``(y, z_Z)`` with the quasi-definite regularization ``±1e-10·max diag`` (always
    nonsingular), refined until the *unregularized* residual is at round-off (iterative
    refinement converges on the range of a consistent singular system and leaves its null
    space, the non-unique edge forces, alone). ``out_grad = h∘z + g − Eᵀy`` (the bound
    multipliers ``zl − zu`` on active bounds, ≈ 0 on free variables).
    """
    k, nz = e.size, h.size
    bound = at_l | at_u
    F = ~bound & (h > 0.0)
    Zm = ~bound & (h <= 0.0)
    zidx = np.flatnonzero(Zm)
    nZ = zidx.size
    zb = np.zeros(nz)
    for i in range(nz):
        if at_l[i]:
            zb[i] = l[i]
        elif at_u[i]:
            zb[i] = u[i]
    hinv = np.zeros(nz)
    for i in range(nz):
        if F[i]:
            hinv[i] = 1.0 / h[i]
    n = k + nZ
    K = np.zeros((n, n))
    _normal(ptr, rows, vals, hinv, F, K)
    for jj in range(nZ):
        j = zidx[jj]
        for p in range(ptr[j], ptr[j + 1]):
            K[rows[p], k + jj] = vals[p]
            K[k + jj, rows[p]] = vals[p]
    rhs = np.empty(n)
    rhs[:k] = e - _matvec(ptr, rows, vals, zb, k) + _matvec(ptr, rows, vals, hinv * g, k)
    for jj in range(nZ):
        rhs[k + jj] = g[zidx[jj]]
    x = np.empty(n)
    x[:k] = y
    for jj in range(nZ):
        x[k + jj] = z[zidx[jj]]
    scale = 1.0
    for r in range(n):
        scale = max(scale, abs(rhs[r]))
    Kr = K.copy()
    dmax = 0.0
    for r in range(k):
        dmax = max(dmax, abs(K[r, r]))
    reg = 1e-10 * max(dmax, 1.0)
    for r in range(k):
        Kr[r, r] += reg
    for jj in range(nZ):
        Kr[k + jj, k + jj] = -reg
    piv = np.zeros(n, dtype=np.int64)
    if not _lu(Kr, piv):
        return False
    for _ in range(10):
        r = rhs - K @ x
        if np.max(np.abs(r)) <= 1e-15 * scale:
            break
        dx = _lu_solve(Kr, piv, r)
        if not np.all(np.isfinite(dx)):
            return False
        x += dx
    kx = 0.0
    for r in range(n):
        for q in range(n):
            kx = max(kx, abs(K[r, q]))
    # relative to the terms that cancel: with curvatures spread over 1e8 (Newton models of
    # large powers) ‖K‖‖x‖ can exceed ‖rhs‖ by orders of magnitude
    if np.max(np.abs(rhs - K @ x)) > 1e-12 * max(scale, kx * np.max(np.abs(x))):
        return False
    out_y[:] = x[:k]
    ety = _rmatvec(ptr, rows, vals, out_y)
    for i in range(nz):
        out_z[i] = hinv[i] * (ety[i] - g[i]) if F[i] else zb[i]
    for jj in range(nZ):
        out_z[zidx[jj]] = x[k + jj]
    out_grad[:] = h * out_z + g - ety
    return True


@njit(cache=True, error_model="numpy")
def polish(h, g, c, pw, ptr, rows, vals, e, l, u, z, y, at_l, at_u, out_z, out_y, out_grad):
    """Exact KKT point near ``(z, y)`` from a guessed active set; True if one was found.

    A few passes of a primal-dual active-set correction of the guess: variables that come out
    beyond a bound are put on it, active bounds whose multiplier has the wrong sign are freed,
    and the KKT system is solved again (:func:`_kkt_on`). With a power term (``c ≠ 0``) each
    pass is Newton's method on the active set (the objective's second-order model at the
    current point, up to 12 steps, quadratically convergent from the interior-point iterate).
    Accepted when nothing changes: the point is within 1e-12 of its bounds (relative to their
    size), meets the equations to 1e-10 relative (the polish of :mod:`recruitment.polish` uses
    the same), and the bound multipliers of the true gradient have the right sign to 1e-9
    relative -- an exact KKT point of the whole problem up to round-off. ``at_l``/``at_u`` are
    updated in place.
    """
    k, nz = e.size, h.size
    power = False
    for i in range(nz):
        if c[i] > 0.0:
            power = True
    scale_e = 1.0
    for q in range(k):
        scale_e = max(scale_e, abs(e[q]))
    grad = np.zeros(nz)
    hess = np.zeros(nz)
    heff = h.copy()
    geff = g.copy()
    zc = z.copy()
    yc = y.copy()
    released = np.zeros(nz, dtype=np.bool_)
    for _ in range(5):
        for _newton in range(12 if power else 1):
            if power:
                _grad_hess(h, g, c, pw, zc, grad, hess)
                # model curvature floored at 1e-8 of the largest (as the Newton QPs of
                # solve_power): an element at 0 has none for p > 2 and would jump anywhere
                hmax = 0.0
                for i in range(nz):
                    if hess[i] < 1e300:
                        hmax = max(hmax, hess[i])
                for i in range(nz):
                    hi = hess[i] if hess[i] < 1e300 else 0.0
                    if c[i] > 0.0:
                        hi = max(hi, 1e-8 * hmax)
                    heff[i] = hi
                    geff[i] = grad[i] - hi * zc[i]
            if not _kkt_on(heff, geff, ptr, rows, vals, e, l, u, zc, yc, at_l, at_u, out_z,
                           out_y, out_grad):
                return False
            # convergence of the variables with curvature only: the zero-cost contact edges
            # may drift in the null space of their (dependent) columns from step to step
            step = 0.0
            size = 1.0
            for i in range(nz):
                if heff[i] > 0.0:
                    step = max(step, abs(out_z[i] - zc[i]))
                    size = max(size, abs(out_z[i]))
            if pw > 2.0 and _newton > 0:
                # p > 2: an element whose optimum is its bound with a zero multiplier has no
                # curvature there and Newton only halves its distance per step (ratio
                # (p - 2)/(p - 1)); one seen closing in like that, or already within 1e-6,
                # is taken to the bound now (and freed below if its multiplier disagrees)
                ratio = (pw - 2.0) / (pw - 1.0)
                for i in range(nz):
                    if (c[i] > 0.0 and not (at_l[i] or at_u[i] or released[i])
                            and np.isfinite(l[i])):
                        d_new, d_old = out_z[i] - l[i], zc[i] - l[i]
                        if d_new <= 1e-6 * max(1.0, abs(l[i])) or (
                                0.0 < d_new < d_old and abs(d_new - ratio * d_old) <= 0.1 * d_old):
                            at_l[i] = True
            zc[:] = out_z
            yc[:] = out_y
            if step <= 1e-14 * size:
                break
        if power:
            _grad_hess(h, g, c, pw, out_z, grad, hess)
            out_grad[:] = grad - _rmatvec(ptr, rows, vals, out_y)
        gs = 1.0
        for i in range(nz):
            gs = max(gs, abs(g[i]), c[i] * pw, abs(out_grad[i]) if (at_l[i] or at_u[i]) else 0.0)
        sign_tol = 1e-9 * gs
        changed = False
        for i in range(nz):
            tl = 1e-12 * max(1.0, abs(l[i])) if np.isfinite(l[i]) else 0.0
            tu = 1e-12 * max(1.0, abs(u[i])) if np.isfinite(u[i]) else 0.0
            if at_l[i]:
                if out_grad[i] < -sign_tol:
                    at_l[i] = False
                    released[i] = True
                    changed = True
            elif at_u[i]:
                if out_grad[i] > sign_tol:
                    at_u[i] = False
                    released[i] = True
                    changed = True
            elif out_z[i] < l[i] - tl:
                at_l[i] = True
                changed = True
            elif out_z[i] > u[i] + tu:
                at_u[i] = True
                changed = True
            elif abs(out_grad[i]) > sign_tol:
                return False  # a free variable not stationary: singular, unreliable
        if not changed:
            for i in range(nz):
                out_z[i] = min(max(out_z[i], l[i]), u[i])
            rp = e - _matvec(ptr, rows, vals, out_z, k)
            return np.max(np.abs(rp)) <= 1e-10 * scale_e
    return False
