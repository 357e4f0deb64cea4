r"""Compiled Mehrotra predictor-corrector interior point, and its active-set polish.

Solves (see :mod:`recruitment.interior` for the why)::

    minimize ½ Σ h_i z_i² + gᵀz   s.t.  E z = e,  l ≤ z ≤ u        (h ≥ 0 diagonal)

with no fixed variables (``l < u``; the caller removes them). Multipliers: ``y`` of ``E z = e``
in the convention ``h∘z + g − Eᵀy − zl + zu = 0``, ``zl, zu ≥ 0`` of the finite lower / upper
bounds, slacks ``sl = z − l``, ``su = u − z``.

One Newton step on the perturbed KKT conditions (``sl∘zl = su∘zu = σμ``) reduces, with
``Φ = h + zl/sl + zu/su`` (diagonal), to the k × k normal equations ``E Φ⁻¹ Eᵀ Δy = r``.
Variables with ``Φ = 0`` -- zero curvature and no finite bound, e.g. the pole-hinge drivers --
have no Φ⁻¹; they stay in the system as an augmented block::

    [ E_P Φ_P⁻¹ E_Pᵀ   E_Z ] [Δy  ]   [ r_p − E_P Φ_P⁻¹ ρ_P ]
    [ E_Zᵀ              0  ] [Δz_Z] = [ −ρ_Z                ]

(symmetric indefinite, solved by LU: ``E_P Φ_P⁻¹ E_Pᵀ`` alone is singular in rows that only
a driver enters). Two solves per iteration with the same matrix: predictor and corrector
(Mehrotra 1992). ``E`` is used column-sparse: a muscle element crosses a few joints, so its
column has a handful of nonzeros and ``E Φ⁻¹ Eᵀ`` is a sum of small outer products (≈ 20 000
flops on the skier instead of 700 000 dense). Starting point: the least-norm solution of
``E z = e`` from the box centres, pushed into the interior.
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
def _matvec(ptr, rows, vals, x, k):
    out = np.zeros(k)
    for j in range(ptr.size - 1):
        xj = x[j]
        if xj != 0.0:
            for p in range(ptr[j], ptr[j + 1]):
                out[rows[p]] += vals[p] * xj
    return out


@njit(cache=True, error_model="numpy")
def _rmatvec(ptr, rows, vals, y):
    nz = ptr.size - 1
    out = np.zeros(nz)
    for j in range(nz):
        s = 0.0
        for p in range(ptr[j], ptr[j + 1]):
            s += vals[p] * y[rows[p]]
        out[j] = s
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
def _max_step(v, dv, mask):
    a = 1.0
    for i in range(v.size):
        if mask[i] and dv[i] < 0.0:
            r = -v[i] / dv[i]
            if r < a:
                a = r
    return a


@njit(cache=True, error_model="numpy")
def interior_point(h, g, ptr, rows, vals, e, l, u, tol, polish_mu, max_iter, z, y, zl, zu,
                   trace, out_z, out_y, out_grad, at_l, at_u):
    """Interior point, polished; returns ``(status, iterations, polished)``.

    ``z, y, zl, zu`` receive the interior-point iterate. Once ``μ ≤ polish_mu·scale`` every
    iterate's active set (Tapia's indicator: slack below multiplier) is handed to
    :func:`polish`; the first success ends the run (``polished``: ``out_z, out_y, out_grad``
    and ``at_l, at_u`` hold the exact KKT point). Otherwise the run ends at the tolerances
    below with the unpolished iterate.

    ``trace`` (max_iter, 4) receives per iteration the primal and dual residuals, μ and the
    step length (diagnostics; pass a (0, 4) array to skip).

    Stops when the primal residual is below ``tol·max(1, ‖e‖∞)``, the dual residual below
    ``tol·max(1, ‖g‖∞, ‖h‖∞)`` and the mean complementarity below ``tol·max(1, ‖g‖∞, ‖h‖∞)``.
    """
    k, nz = e.size, h.size
    hl = np.isfinite(l)
    hu = np.isfinite(u)
    zmask = (h <= 0.0) & ~hl & ~hu
    nZ = 0
    for i in range(nz):
        if zmask[i]:
            nZ += 1
    zidx = np.empty(nZ, dtype=np.int64)
    c = 0
    for i in range(nz):
        if zmask[i]:
            zidx[c] = i
            c += 1
    use = ~zmask
    nb = 0
    for i in range(nz):
        nb += int(hl[i]) + int(hu[i])
    scale_e = 1.0
    for r in range(k):
        scale_e = max(scale_e, abs(e[r]))
    scale_g = 1.0
    for i in range(nz):
        scale_g = max(scale_g, abs(g[i]), h[i])
    tp = tol * scale_e
    td = tol * scale_g
    K = np.zeros((k + nZ, k + nZ))
    piv = np.zeros(k + nZ, dtype=np.int64)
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
    for i in range(nz):
        mu0 += abs(h[i] * z[i] + g[i])
    mu0 = 0.1 * (1.0 + mu0 / max(nz, 1))
    for i in range(nz):
        zl[i] = mu0 / (z[i] - l[i]) if hl[i] else 0.0
        zu[i] = mu0 / (u[i] - z[i]) if hu[i] else 0.0
    y[:] = 0.0
    # --- iterations
    sl = np.ones(nz)
    su = np.ones(nz)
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
        rd = h * z + g - _rmatvec(ptr, rows, vals, y) - zl + zu
        rp = e - _matvec(ptr, rows, vals, z, k)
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
            for i in range(nz):
                at_l[i] = hl[i] and sl[i] < zl[i]
                at_u[i] = hu[i] and su[i] < zu[i] and not at_l[i]
            if polish(h, g, ptr, rows, vals, e, l, u, z, y, at_l, at_u, out_z, out_y,
                      out_grad):
                return OPTIMAL, it, True
        if np.max(np.abs(rp)) <= tp and np.max(np.abs(rd)) <= td and mu <= td:
            status = OPTIMAL
            break
        if np.max(np.abs(y)) > _DIVERGE * scale_g or np.max(np.abs(z)) > _DIVERGE * scale_e:
            status = DIVERGED
            break
        for i in range(nz):
            if zmask[i]:
                continue
            phi = h[i]
            if hl[i]:
                phi += zl[i] / sl[i]
            if hu[i]:
                phi += zu[i] / su[i]
            if not phi > 0.0:
                return SINGULAR, it, False
            phiinv[i] = 1.0 / phi
        _normal(ptr, rows, vals, phiinv, use, K)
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
        if not _lu(K, piv):
            return SINGULAR, it, False
        for corrector in range(2):
            if corrector == 0:
                for i in range(nz):
                    rl[i] = -sl[i] * zl[i] if hl[i] else 0.0
                    ru[i] = -su[i] * zu[i] if hu[i] else 0.0
            else:
                # σ from the affine step (Mehrotra's heuristic)
                ap = min(_max_step(sl, dz, hl), _max_step(su, -dz, hu))
                ad = min(_max_step(zl, dzl, hl), _max_step(zu, dzu, hu))
                a = min(ap, ad)
                mu_aff = 0.0
                for i in range(nz):
                    if hl[i]:
                        mu_aff += (sl[i] + a * dz[i]) * (zl[i] + a * dzl[i])
                    if hu[i]:
                        mu_aff += (su[i] - a * dz[i]) * (zu[i] + a * dzu[i])
                mu_aff /= max(nb, 1)
                sigma = (mu_aff / mu) ** 3 if mu > 0.0 else 0.0
                for i in range(nz):
                    rl[i] = sigma * mu - sl[i] * zl[i] - dz[i] * dzl[i] if hl[i] else 0.0
                    ru[i] = sigma * mu - su[i] * zu[i] + dz[i] * dzu[i] if hu[i] else 0.0
            for i in range(nz):
                v = -rd[i]
                if hl[i]:
                    v += rl[i] / sl[i]
                if hu[i]:
                    v -= ru[i] / su[i]
                rz[i] = v
            tmp = np.where(zmask, 0.0, phiinv * rz)
            rhs[:k] = rp - _matvec(ptr, rows, vals, tmp, k)
            for jj in range(nZ):
                rhs[k + jj] = -rz[zidx[jj]]
            sol = _lu_solve(K, piv, rhs)
            if not np.all(np.isfinite(sol)):
                return SINGULAR, it, False
            dy[:] = sol[:k]
            ety = _rmatvec(ptr, rows, vals, dy)
            for i in range(nz):
                dz[i] = phiinv[i] * (rz[i] + ety[i]) if not zmask[i] else 0.0
            for jj in range(nZ):
                dz[zidx[jj]] = sol[k + jj]
            for i in range(nz):
                dzl[i] = (rl[i] - zl[i] * dz[i]) / sl[i] if hl[i] else 0.0
                dzu[i] = (ru[i] + zu[i] * dz[i]) / su[i] if hu[i] else 0.0
        ap = min(_max_step(sl, dz, hl), _max_step(su, -dz, hu))
        ad = min(_max_step(zl, dzl, hl), _max_step(zu, dzu, hu))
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
    nZ = 0
    for i in range(nz):
        if Zm[i]:
            nZ += 1
    zidx = np.empty(nZ, dtype=np.int64)
    c = 0
    for i in range(nz):
        if Zm[i]:
            zidx[c] = i
            c += 1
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
    if np.max(np.abs(rhs - K @ x)) > 1e-12 * scale:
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
def polish(h, g, ptr, rows, vals, e, l, u, z, y, at_l, at_u, out_z, out_y, out_grad):
    """Exact KKT point near ``(z, y)`` from a guessed active set; True if one was found.

    A few passes of a primal-dual active-set correction of the guess: variables that come out
    beyond a bound are put on it, active bounds whose multiplier has the wrong sign are freed,
    and the KKT system is solved again (:func:`_kkt_on`). Accepted when nothing changes: the
    point is within 1e-12 of its bounds (relative to their size), meets the equations to
    1e-12 relative, and the bound multipliers have the right sign to 1e-9 relative -- an exact
    KKT point of the whole QP up to round-off. ``at_l``/``at_u`` are updated in place.
    """
    k, nz = e.size, h.size
    scale_e = 1.0
    for q in range(k):
        scale_e = max(scale_e, abs(e[q]))
    for _ in range(4):
        if not _kkt_on(h, g, ptr, rows, vals, e, l, u, z, y, at_l, at_u, out_z, out_y,
                       out_grad):
            return False
        gs = 1.0
        for i in range(nz):
            gs = max(gs, abs(g[i]), abs(out_grad[i]) if (at_l[i] or at_u[i]) else 0.0)
        sign_tol = 1e-9 * gs
        changed = False
        for i in range(nz):
            tl = 1e-12 * max(1.0, abs(l[i])) if np.isfinite(l[i]) else 0.0
            tu = 1e-12 * max(1.0, abs(u[i])) if np.isfinite(u[i]) else 0.0
            if at_l[i]:
                if out_grad[i] < -sign_tol:
                    at_l[i] = False
                    changed = True
            elif at_u[i]:
                if out_grad[i] > sign_tol:
                    at_u[i] = False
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
            return np.max(np.abs(rp)) <= 1e-12 * scale_e
    return False
