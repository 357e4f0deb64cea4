"""Tests of skier_pin.muscles (Holmberg 2012, eqs. 17-31; De Groote et al. 2016 curves).

The reference curves and residuals below are written independently of the module (plain
``math``, scalar code, the constants typed from OpenSim's DeGrooteFregly2016Muscle).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from skier_pin.muscles import (
    MODEL_NAMES,
    OPENSIM_CURVES,
    PAPER_CURVES,
    ConstantForce,
    Hill,
    MuscleInputError,
    MuscleParameters,
    RigidTendonHill,
    SolveStatus,
    get_muscle_model,
)

# ------------------------------------------------------------------ reference curves

B = (
    (0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
    (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
    (0.1, 1.0, 0.353553390593274, 0.0),
)
D1, D2, D3, D4 = -0.3211346127989808, -8.149, -0.374, 0.8825327733249912


def fl_ref(l: float) -> float:
    total = 0.0
    for b1, b2, b3, b4 in B:
        total += b1 * math.exp(-0.5 * (l - b2) ** 2 / (b3 + b4 * l) ** 2)
    return total


def fpe_ref(l: float) -> float:
    if l <= 1.0:
        return 0.0
    return (math.exp(4.0 * (l - 1.0) / 0.6) - 1.0) / (math.exp(4.0) - 1.0)


def fv_ref(v: float) -> float:
    w = D2 * v + D3
    return max(0.0, D1 * math.log(w + math.sqrt(w * w + 1.0)) + D4) if w >= 0 else max(
        0.0, -D1 * math.log(-w + math.sqrt(w * w + 1.0)) + D4)


def ft_ref(lt: float, strain: float = 0.049) -> float:
    """Tendon force at normalised length ``lt = L_t/L_slack`` (c1 = c3 = 0.2, c2 = 1)."""
    kT = math.log(6.0) / strain
    return max(0.0, 0.2 * math.exp(kT * (lt - 1.0)) - 0.2)


def fibre_geometry(l_ce: float, alpha: float) -> tuple[float, float]:
    """(sin, cos) of the pennation angle from constant thickness, independent of the module."""
    if alpha == 0.0:
        return 0.0, 1.0
    sin_t = math.sin(alpha) / l_ce
    return sin_t, math.sqrt(max(0.0, 1.0 - sin_t * sin_t))


def residual_ref(x: float, a: float, L_mt: float, L_dot: float, e: dict) -> float:
    """Left side of eq. (17) at projected fibre length x = L_ce cos(theta)."""
    h = e["L_opt"] * math.sin(e["pennation"])
    L_ce = math.hypot(x, h)
    cos = x / L_ce if L_ce > 0 else 1.0
    l = L_ce / e["L_opt"]
    v = L_dot * cos / (e["L_opt"] * e.get("v_max", 10.0))
    f_t = ft_ref((L_mt - x) / e["L_slack"], e.get("tendon_strain", 0.049))
    return f_t - (fpe_ref(l) + a * fl_ref(l) * fv_ref(v)) * cos


def element(F_max=1000.0, L_opt=0.1, L_slack=0.2, pennation=0.0, v_max=10.0, **kw):
    return dict(F_max=F_max, L_opt=L_opt, L_slack=L_slack, pennation=pennation, v_max=v_max,
                **kw)


def random_elements(rng, n, max_ratio=8.0, max_alpha=0.5):
    rows = []
    for _ in range(n):
        L_opt = rng.uniform(0.03, 0.3)
        rows.append(element(
            F_max=rng.uniform(50, 3000), L_opt=L_opt,
            L_slack=L_opt * rng.uniform(0.2, max_ratio),
            pennation=rng.uniform(0.0, max_alpha) if rng.random() < 0.7 else 0.0,
            v_max=rng.uniform(6, 12), tendon_strain=rng.uniform(0.03, 0.07)))
    return rows


def random_frame(rng, rows, stretch=(0.5, 1.5), speed=3.0):
    L_mt = np.array([e["L_slack"] * rng.uniform(0.99, 1.06)
                     + e["L_opt"] * math.cos(e["pennation"]) * rng.uniform(*stretch)
                     for e in rows])
    L_dot = np.array([rng.uniform(-speed, speed) * e["L_opt"] for e in rows])
    return L_mt, L_dot


# ---------------------------------------------------------------------------- curves


def test_curve_sanity_values():
    c = OPENSIM_CURVES
    assert abs(float(c.active_force_length(1.0)) - 1.0) < 1e-6
    assert abs(float(c.force_velocity(0.0)) - 1.0) < 1e-9
    assert abs(float(c.force_velocity(-1.0))) < 1e-4
    assert float(c.force_velocity(-1.5)) == 0.0  # clamped
    kT = c.tendon_stiffness(0.049)
    assert float(c.tendon_strain_at_one(kT)) == pytest.approx(0.049, abs=1e-15)
    assert float(c.tendon_force_length(1.049, kT)) == pytest.approx(1.0, abs=1e-12)
    assert float(c.tendon_force_length(1.0, kT)) == pytest.approx(0.0, abs=1e-15)
    assert float(c.tendon_force_length(0.97, kT)) == 0.0
    assert float(c.passive_force_length(0.8)) == 0.0
    assert float(c.passive_force_length(1.6)) == pytest.approx(1.0)  # e0 = 0.6
    # the paper's rounded constants: kT = 35 <=> 4.736 % strain at F_max
    assert float(PAPER_CURVES.tendon_strain_at_one(35.0)) == pytest.approx(0.0473595, abs=1e-6)
    assert float(PAPER_CURVES.tendon_stiffness(0.0473594704)) == pytest.approx(35.0, rel=1e-8)
    assert float(PAPER_CURVES.force_velocity(0.0)) == pytest.approx(1.0023206, abs=1e-6)


def test_curves_match_reference_formulas():
    c = OPENSIM_CURVES
    ls = np.linspace(0.0, 2.5, 251)
    np.testing.assert_allclose(c.active_force_length(ls), [fl_ref(v) for v in ls],
                               rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(c.passive_force_length(ls), [fpe_ref(v) for v in ls],
                               rtol=1e-13, atol=1e-15)
    vs = np.linspace(-1.5, 1.5, 301)
    np.testing.assert_allclose(c.force_velocity(vs), [fv_ref(v) for v in vs],
                               rtol=1e-13, atol=1e-13)
    lts = np.linspace(0.95, 1.08, 131)
    kT = c.tendon_stiffness(0.06)
    np.testing.assert_allclose(c.tendon_force_length(lts, kT), [ft_ref(v, 0.06) for v in lts],
                               rtol=1e-12, atol=1e-14)


# --------------------------------------------------------------------------- constant


def test_constant_model_is_exactly_unit_gain():
    rng = np.random.default_rng(1)
    rows = random_elements(rng, 50)
    p = MuscleParameters.from_dicts(rows)
    m = get_muscle_model("constant", p)
    assert isinstance(m, ConstantForce)
    L_mt, L_dot = random_frame(rng, rows)
    s = m.linearize(L_mt, L_dot)
    assert np.array_equal(s.f0, np.zeros(50))
    assert np.array_equal(s.H, np.ones(50))
    a = rng.uniform(0, 1, 50)
    np.testing.assert_array_equal(s.tendon_force(a), p.F_max * a)
    out = m.evaluate(L_mt, L_dot, a)
    np.testing.assert_array_equal(out.F_m, p.F_max * a)  # eq. (31)
    np.testing.assert_array_equal(out.F_t, p.F_max * a)
    assert np.all(out.F_pe == 0.0) and np.all(out.fibre.theta == 0.0)


# ------------------------------------------------------------------------------ rigid


def test_rigid_at_optimal_length_gives_cos_alpha():
    alphas = [0.0, 0.1, 0.3, 0.5]
    rows = [element(L_opt=0.08, L_slack=0.25, pennation=al) for al in alphas]
    p = MuscleParameters.from_dicts(rows)
    m = get_muscle_model("rigid", p)
    assert isinstance(m, RigidTendonHill)
    L_mt = np.array([e["L_slack"] + e["L_opt"] * math.cos(e["pennation"]) for e in rows])
    s = m.linearize(L_mt, np.zeros(4))
    for i, al in enumerate(alphas):
        f1 = s.f0[i] + s.H[i]
        exact = (fl_ref(1.0) * fv_ref(0.0) + fpe_ref(1.0)) * math.cos(al)
        assert f1 == pytest.approx(exact, abs=1e-12)
        assert abs(f1 - math.cos(al)) < 2e-3
        assert s.f0[i] == pytest.approx(0.0, abs=1e-14)  # f_pe(1) = 0 (l = 1 up to rounding)
        assert s.active.l_ce[i] == pytest.approx(1.0, abs=1e-14)
        assert s.active.theta[i] == pytest.approx(al, abs=1e-14)


def test_rigid_matches_independent_formulas():
    rng = np.random.default_rng(2)
    rows = random_elements(rng, 200)
    p = MuscleParameters.from_dicts(rows)
    L_mt, L_dot = random_frame(rng, rows, stretch=(0.3, 1.7), speed=12.0)
    s = RigidTendonHill(p).linearize(L_mt, L_dot)
    for i, e in enumerate(rows):
        x = L_mt[i] - e["L_slack"]
        if x <= 0:
            assert s.f0[i] == 0.0 and s.H[i] == 0.0
            assert s.active.status[i] == SolveStatus.MTU_SHORT
            continue
        h = e["L_opt"] * math.sin(e["pennation"])
        L_ce = math.hypot(x, h)
        l, cos = L_ce / e["L_opt"], x / L_ce
        v = L_dot[i] * cos / (e["L_opt"] * e["v_max"])
        assert s.f0[i] == pytest.approx(fpe_ref(l) * cos, rel=1e-12, abs=1e-15)
        assert s.H[i] == pytest.approx(fl_ref(l) * fv_ref(v) * cos, rel=1e-12, abs=1e-15)
        assert s.active.L_ce_dot[i] == pytest.approx(L_dot[i] * cos, rel=1e-14, abs=1e-18)
    # exactly affine: evaluate at a equals f0 + H a
    a = rng.uniform(0, 1, 200)
    out = RigidTendonHill(p).evaluate(L_mt, L_dot, a)
    np.testing.assert_allclose(out.F_t, p.F_max * (s.f0 + s.H * a), rtol=1e-14)


# ------------------------------------------------------------------------------- hill


def check_hill_state(rows, L_mt, L_dot, fib, a, tol=1e-9):
    """Eq. (17) residual, geometry (18)-(20), (27) recomputed from the returned state."""
    for i, e in enumerate(rows):
        st_i = int(fib.status[i])
        assert st_i != SolveStatus.NOT_CONVERGED, i
        if st_i == SolveStatus.MTU_SHORT:  # L_mt below the slack length: no force
            assert fib.f_t[i] == 0.0
            continue
        L_opt, alpha = e["L_opt"], e["pennation"]
        l_ce, theta = float(fib.l_ce[i]), float(fib.theta[i])
        L_ce = l_ce * L_opt
        assert fib.L_ce[i] == pytest.approx(L_ce, rel=1e-15)  # eq. (20)
        # constant thickness and eq. (18) with the returned angle
        assert L_ce * math.sin(theta) == pytest.approx(L_opt * math.sin(alpha), rel=1e-12,
                                                       abs=1e-16)
        assert fib.L_t[i] + L_ce * math.cos(theta) == pytest.approx(L_mt[i], rel=1e-12,
                                                                    abs=1e-16)
        # the angle from the fibre length alone (ill-conditioned when theta -> 90 deg)
        sin_t, cos_t = fibre_geometry(l_ce, alpha)
        if cos_t > 0.05:
            assert math.cos(theta) == pytest.approx(cos_t, rel=1e-9)
        else:
            cos_t = math.cos(theta)
        # eq. (27)
        v = L_dot[i] * cos_t / (L_opt * e["v_max"])
        assert fib.L_ce_dot[i] == pytest.approx(L_dot[i] * cos_t, rel=1e-9, abs=1e-15)
        assert fib.l_ce_dot[i] == pytest.approx(v, rel=1e-9, abs=1e-15)
        # curves at the state
        assert fib.f_l[i] == pytest.approx(fl_ref(l_ce), rel=1e-10, abs=1e-13)
        assert fib.f_v[i] == pytest.approx(fv_ref(v), rel=1e-10, abs=1e-12)
        assert fib.f_pe[i] == pytest.approx(fpe_ref(l_ce), rel=1e-10, abs=1e-13)
        if e["L_slack"] == 0.0:  # modelled as a vanishing rigid tendon (1e-9 L_opt)
            continue
        lt = (L_mt[i] - L_ce * cos_t) / e["L_slack"]
        f_t = ft_ref(lt, e["tendon_strain"])
        assert fib.f_t[i] == pytest.approx(f_t, rel=1e-8, abs=1e-10)
        if st_i in (SolveStatus.CONVERGED, SolveStatus.TENDON_SLACK):
            R = f_t - (fpe_ref(l_ce) + a * fl_ref(l_ce) * fv_ref(v)) * cos_t
            assert abs(R) <= tol * (1.0 + f_t), (i, R, st_i)


@pytest.mark.parametrize("max_alpha", [0.0, 0.5])
def test_hill_solves_eqs_23_and_24(max_alpha):
    rng = np.random.default_rng(3)
    rows = random_elements(rng, 300, max_alpha=max_alpha)
    p = MuscleParameters.from_dicts(rows)
    L_mt, L_dot = random_frame(rng, rows)
    m = get_muscle_model("hill", p)
    assert isinstance(m, Hill)
    s = m.linearize(L_mt, L_dot)
    check_hill_state(rows, L_mt, L_dot, s.rest, 0.0)
    check_hill_state(rows, L_mt, L_dot, s.active, 1.0)
    np.testing.assert_array_equal(s.f0, s.rest.f_t)
    np.testing.assert_allclose(s.f0 + s.H, s.active.f_t, rtol=1e-15, atol=1e-15)
    assert np.all(s.f0 >= 0.0) and np.all(s.H >= 0.0)
    assert np.count_nonzero(s.rest.status == SolveStatus.CONVERGED) > 50
    assert np.count_nonzero(s.active.status == SolveStatus.CONVERGED) > 200
    np.testing.assert_allclose(s.tendon_force(0.4), p.F_max * (s.f0 + 0.4 * s.H))


def test_hill_against_brentq_element_by_element():
    rng = np.random.default_rng(4)
    rows = random_elements(rng, 250, max_ratio=12.0)
    p = MuscleParameters.from_dicts(rows)
    L_mt, L_dot = random_frame(rng, rows, stretch=(0.8, 1.6))
    s = Hill(p).linearize(L_mt, L_dot)
    checked0 = checked1 = 0
    for i, e in enumerate(rows):
        L_opt, h = e["L_opt"], e["L_opt"] * math.sin(e["pennation"])
        x_s = L_mt[i] - e["L_slack"]
        x_pe0 = L_opt * math.cos(e["pennation"])
        # a = 0: unique root in (x_pe0, x_s) when the tendon is taut there
        if x_s > x_pe0:
            x0 = brentq(residual_ref, x_pe0, x_s, args=(0.0, L_mt[i], L_dot[i], e),
                        xtol=1e-15, rtol=1e-15, maxiter=500)
            assert s.rest.l_ce[i] == pytest.approx(math.hypot(x0, h) / L_opt, abs=1e-10)
            checked0 += 1
        else:
            x0 = max(x_s, 0.0)
            assert s.rest.status[i] in (SolveStatus.TENDON_SLACK, SolveStatus.MTU_SHORT)
            assert s.f0[i] == 0.0
        # a = 1: the largest sign change of the residual on (0, x0], by dense sampling
        if x0 <= 0.0:
            continue
        xs = np.linspace(x0 * 1e-9, x0, 3001)
        r = np.array([residual_ref(x, 1.0, L_mt[i], L_dot[i], e) for x in xs])
        if r[-1] >= 0.0:  # tendon stays slack at x0 (no active force there)
            assert s.active.f_t[i] == pytest.approx(s.rest.f_t[i], abs=1e-12)
            continue
        k = np.flatnonzero((r[:-1] > 0.0) & (r[1:] <= 0.0))
        assert k.size > 0
        j = k[-1]
        x1 = brentq(residual_ref, xs[j], xs[j + 1], args=(1.0, L_mt[i], L_dot[i], e),
                    xtol=1e-15, rtol=1e-15, maxiter=500)
        assert s.active.l_ce[i] == pytest.approx(math.hypot(x1, h) / L_opt, abs=1e-10), i
        checked1 += 1
    assert checked0 > 100 and checked1 > 200


def multiple_root_case():
    """An element whose eq. (24) has three roots (compliant tendon, lengthening)."""
    L_opt, ratio = 0.05, 30.0
    e = element(L_opt=L_opt, L_slack=ratio * L_opt, pennation=0.0, tendon_strain=0.049)
    L_mt = e["L_slack"] * 1.0625 + L_opt
    L_dot = 1.0 * L_opt * 10.0
    return e, L_mt, L_dot


# compliant tendons (L_slack/L_opt ~ 40-80) with two stable roots of eq. (24); in the first
# two Newton started at the rest length alone (n_scan=1) lands on the smaller root; the
# third has pennation (general kernel) and a positive excursion narrower than a scan cell
SEVERAL_ROOTS = [  # L_slack/L_opt, pennation, tendon strain, L_mt [m], L_mt_dot [m/s]
    (47.91706878706411, 0.0, 0.0755227059348928, 2.6282657688468563, 0.15034242933424513),
    (40.56161645987963, 0.0, 0.09154507224463793, 2.2709487404207325, 0.29031026258262393),
    (78.36642757047258, 0.21549411785345626, 0.07104454404976562, 4.256361073442306,
     0.7039387275281555),
]


@pytest.mark.parametrize("case", range(len(SEVERAL_ROOTS)))
def test_hill_returns_largest_root_of_several(case):
    ratio, alpha, strain, L_mt, L_dot = SEVERAL_ROOTS[case]
    e = element(F_max=1.0, L_opt=0.05, L_slack=ratio * 0.05, pennation=alpha,
                tendon_strain=strain)
    h = 0.05 * math.sin(alpha)
    p = MuscleParameters.from_dicts([e])
    s = Hill(p).linearize(np.array([L_mt]), np.array([L_dot]))
    x0 = float(s.rest.L_ce[0] * math.cos(s.rest.theta[0]))
    xs = np.linspace(x0 * 1e-9, x0, 20001)
    r = np.array([residual_ref(x, 1.0, L_mt, L_dot, e) for x in xs])
    k = np.flatnonzero((r[:-1] > 0.0) & (r[1:] <= 0.0))
    assert k.size == 2  # two stable roots (and one unstable between them)
    roots = [brentq(residual_ref, xs[j], xs[j + 1], args=(1.0, L_mt, L_dot, e), xtol=1e-15)
             for j in k]
    assert s.active.l_ce[0] == pytest.approx(math.hypot(roots[-1], h) / 0.05, abs=1e-10)
    if case < 2:  # the scan matters here: Newton from x0 alone finds the smaller root
        no_scan = Hill(p, n_scan=1).linearize(np.array([L_mt]), np.array([L_dot]))
        assert no_scan.active.l_ce[0] == pytest.approx(math.hypot(roots[0], h) / 0.05,
                                                       abs=1e-10)


def test_hill_returns_largest_root_when_several():
    e, L_mt, L_dot = multiple_root_case()
    xs = np.linspace(1e-6, L_mt - e["L_slack"], 40001)
    r = np.array([residual_ref(x, 1.0, L_mt, L_dot, e) for x in xs])
    k = np.flatnonzero(np.sign(r[:-1]) != np.sign(r[1:]))
    assert k.size == 3  # the test case really has three roots
    roots = [brentq(residual_ref, xs[j], xs[j + 1], args=(1.0, L_mt, L_dot, e), xtol=1e-15)
             for j in k]
    p = MuscleParameters.from_dicts([e] * 3)  # also pads n for the vector code path
    s = Hill(p).linearize(np.full(3, L_mt), np.full(3, L_dot))
    assert s.active.l_ce[0] == pytest.approx(roots[-1] / e["L_opt"], abs=1e-10)
    # ... and so does evaluate() at a = 1; F_t is monotone in a across the fold
    m = Hill(p)
    prev = -1.0
    for a in np.linspace(0.0, 1.0, 41):
        out = m.evaluate(np.full(3, L_mt), np.full(3, L_dot), a)
        assert out.F_t[0] >= prev - 1e-9
        prev = out.F_t[0]
    assert prev == pytest.approx(s.tendon_force(1.0)[0], rel=1e-9)


def test_evaluate_solves_eq_17_at_intermediate_activation():
    rng = np.random.default_rng(5)
    rows = random_elements(rng, 120)
    p = MuscleParameters.from_dicts(rows)
    L_mt, L_dot = random_frame(rng, rows)
    m = Hill(p)
    s = m.linearize(L_mt, L_dot)
    prev = None
    for a in np.linspace(0.0, 1.0, 11):
        out = m.evaluate(L_mt, L_dot, a)
        check_hill_state(rows, L_mt, L_dot, out.fibre, a)
        fib = out.fibre
        # eq. (29) from the returned state, with independently evaluated curves
        Fm_ref = [e["F_max"] * a * fl_ref(float(fib.l_ce[i])) * fv_ref(float(fib.l_ce_dot[i]))
                  for i, e in enumerate(rows)]
        np.testing.assert_allclose(out.F_m, Fm_ref, rtol=1e-10, atol=1e-9)
        # equilibrium: F_t = (F_m + F_pe) cos(theta)
        ok = fib.status == SolveStatus.CONVERGED
        np.testing.assert_allclose(out.F_t[ok], ((out.F_m + out.F_pe) * np.cos(fib.theta))[ok],
                                   rtol=1e-8, atol=1e-6)
        if prev is not None:
            assert np.all(out.F_t >= prev - 1e-9 * p.F_max)  # monotone in activation
        prev = out.F_t
        if a == 0.0:
            np.testing.assert_allclose(out.F_t, s.F0, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(prev, s.tendon_force(1.0), rtol=1e-9, atol=1e-9)
    # per-element activation vector
    a_vec = rng.uniform(0, 1, 120)
    out = m.evaluate(L_mt, L_dot, a_vec)
    check_hill_state(rows, L_mt, L_dot, out.fibre, 0.0, tol=np.inf)  # geometry only
    for i, e in enumerate(rows):
        if out.fibre.status[i] == SolveStatus.CONVERGED:
            R = residual_ref(out.fibre.L_ce[i] * math.cos(out.fibre.theta[i]), a_vec[i],
                             L_mt[i], L_dot[i], e)
            assert abs(R) < 1e-9


def test_stiff_tendon_hill_tends_to_rigid():
    rng = np.random.default_rng(6)
    rows = random_elements(rng, 150)
    for e in rows:
        e["tendon_strain"] = 1e-7
    p = MuscleParameters.from_dicts(rows)
    L_mt, L_dot = random_frame(rng, rows, stretch=(0.4, 1.5))
    hill = Hill(p).linearize(L_mt, L_dot)
    rigid = RigidTendonHill(p).linearize(L_mt, L_dot)
    np.testing.assert_allclose(hill.f0, rigid.f0, atol=1e-4)
    np.testing.assert_allclose(hill.H, rigid.H, atol=1e-4)
    np.testing.assert_allclose(hill.active.l_ce, rigid.active.l_ce, atol=1e-5)
    assert np.max(np.abs(hill.active.L_t - p.L_slack)) < 1e-6


def test_default_tendon_differs_from_rigid():  # the previous test can fail
    rng = np.random.default_rng(6)
    rows = random_elements(rng, 150)
    p = MuscleParameters.from_dicts(rows)
    L_mt, L_dot = random_frame(rng, rows, stretch=(0.4, 1.5))
    hill = Hill(p).linearize(L_mt, L_dot)
    rigid = RigidTendonHill(p).linearize(L_mt, L_dot)
    assert np.max(np.abs(hill.H - rigid.H)) > 1e-2


# speeds in units of L_opt v_max; lengths as slack tendon + fibre fraction
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(
            st.floats(0.02, 0.4),  # L_opt
            st.one_of(st.just(0.0), st.floats(0.05, 20.0)),  # L_slack / L_opt
            st.one_of(st.just(0.0), st.floats(1e-3, 1.2)),  # pennation
            st.floats(-0.5, 3.0),  # fibre part of L_mt / L_opt (negative: shorter than slack)
            st.floats(-4.0, 4.0),  # L_mt_dot / (L_opt v_max): beyond -1 -> f_v = 0
            st.floats(0.005, 0.15),  # tendon strain at F_max
        ),
        min_size=1, max_size=12),
    st.sampled_from(["hill", "rigid"]),
)
def test_f0_and_H_nonnegative_everywhere(elems, model):
    rows = [element(L_opt=lo, L_slack=r * lo, pennation=al, v_max=10.0, tendon_strain=e)
            for lo, r, al, _, _, e in elems]
    p = MuscleParameters.from_dicts(rows)
    L_mt = np.array([max(r * lo + f * lo, 1e-4) for lo, r, _, f, _, _ in elems])
    L_dot = np.array([v * lo * 10.0 for lo, _, _, _, v, _ in elems])
    m = get_muscle_model(model, p)
    s = m.linearize(L_mt, L_dot)
    assert np.all(np.isfinite(s.f0)) and np.all(np.isfinite(s.H))
    assert np.all(s.f0 >= 0.0) and np.all(s.H >= 0.0)
    for fib in (s.rest, s.active):
        assert np.all(fib.status != SolveStatus.NOT_CONVERGED)
        assert np.all(np.isfinite(fib.l_ce)) and np.all(fib.l_ce >= 0.0)
    fast = s.active.l_ce_dot < -1.001  # fibre shortening faster than v_max
    assert np.all(s.active.f_v[fast] == 0.0)
    if model == "hill":
        check_hill_state(rows, L_mt, L_dot, s.rest, 0.0, tol=1e-8)
        check_hill_state(rows, L_mt, L_dot, s.active, 1.0, tol=1e-8)
        a = 0.37
        out = m.evaluate(L_mt, L_dot, a)
        # relative round-off too: a tendon stretched far past slack carries ~2e5 N at any
        # activation (hypothesis found one: a = 0.37 came out 3e-11 N above a = 1)
        tol = 1e-9 + 1e-13 * np.abs(s.tendon_force(1.0))
        assert np.all(out.F_t >= s.F0 - tol) and np.all(out.F_t <= s.tendon_force(1.0) + tol)


# ----------------------------------------------------------------------- special cases


def test_slack_short_and_fast_shortening_cases():
    e = element(L_opt=0.1, L_slack=0.3, pennation=0.2)
    p = MuscleParameters.from_dicts([e, e, e, e])
    x_pe0 = 0.1 * math.cos(0.2)
    L_mt = np.array([0.25,  # shorter than the tendon: MTU_SHORT
                     0.3 + 0.5 * x_pe0,  # slack tendon at rest
                     0.3 + 1.3 * x_pe0,  # taut
                     0.3 + 1.1 * x_pe0])  # taut, shortening faster than v_max
    L_dot = np.array([0.0, 0.0, 0.0, -2.0 * 0.1 * 10.0])
    s = Hill(p).linearize(L_mt, L_dot)
    S = SolveStatus
    assert list(s.rest.status) == [S.MTU_SHORT, S.TENDON_SLACK, S.CONVERGED, S.CONVERGED]
    assert s.active.status[0] == S.MTU_SHORT and s.f0[0] == 0.0 and s.H[0] == 0.0
    # slack at rest: tendon exactly at slack, fibre takes the rest of the length, no force
    assert s.f0[1] == 0.0
    assert s.rest.L_t[1] == pytest.approx(0.3, abs=1e-15)
    assert s.H[1] > 0.0 and s.active.status[1] == S.CONVERGED
    # f_v = 0: no active force, the a = 1 state is the a = 0 state
    assert s.active.f_v[3] == 0.0 and s.H[3] == 0.0
    assert s.active.l_ce[3] == pytest.approx(s.rest.l_ce[3], abs=1e-12)
    r = RigidTendonHill(p).linearize(L_mt, L_dot)
    assert r.active.status[0] == S.MTU_SHORT and r.f0[0] == 0.0 and r.H[0] == 0.0
    for model in (Hill(p), RigidTendonHill(p)):
        out = model.evaluate(L_mt, L_dot, 0.5)
        assert out.F_t[0] == 0.0 and out.F_m[0] == 0.0 and out.F_pe[0] == 0.0
        assert out.F_m[2] > 0.0 and out.F_m[3] == 0.0  # f_v = 0 beyond v_max


def test_not_converged_is_reported():
    rng = np.random.default_rng(7)
    rows = random_elements(rng, 40)
    p = MuscleParameters.from_dicts(rows)
    L_mt, L_dot = random_frame(rng, rows, stretch=(1.1, 1.5))
    s = Hill(p, max_iter=1).linearize(L_mt, L_dot)
    assert np.any(s.active.status == SolveStatus.NOT_CONVERGED)
    s = Hill(p).linearize(L_mt, L_dot)
    assert not np.any(s.active.status == SolveStatus.NOT_CONVERGED)


def test_pennated_and_unpennated_kernels_agree():
    rng = np.random.default_rng(8)
    rows = random_elements(rng, 80, max_alpha=0.0)
    L_mt, L_dot = random_frame(rng, rows)
    flat = Hill(MuscleParameters.from_dicts(rows)).linearize(L_mt, L_dot)
    extra = element(pennation=0.3)  # one pennated element switches to the general kernel
    both = Hill(MuscleParameters.from_dicts(rows + [extra])).linearize(
        np.append(L_mt, 0.3), np.append(L_dot, 0.0))
    np.testing.assert_allclose(both.f0[:80], flat.f0, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(both.H[:80], flat.H, rtol=1e-10, atol=1e-12)


def test_scan_off_agrees_where_root_is_unique():
    rng = np.random.default_rng(9)
    rows = random_elements(rng, 100)
    p = MuscleParameters.from_dicts(rows)
    L_mt, L_dot = random_frame(rng, rows)
    a = Hill(p).linearize(L_mt, L_dot)
    b = Hill(p, n_scan=1).linearize(L_mt, L_dot)
    np.testing.assert_allclose(a.H, b.H, rtol=1e-9, atol=1e-12)


def test_zero_slack_length_behaves_as_rigid_fibre():
    rows = [element(L_opt=0.1, L_slack=0.0, pennation=0.0)]
    p = MuscleParameters.from_dicts(rows)
    s = Hill(p).linearize(np.array([0.1]), np.array([0.0]))
    assert s.active.l_ce[0] == pytest.approx(1.0, abs=1e-6)
    assert s.f0[0] + s.H[0] == pytest.approx(1.0, abs=1e-3)


# ------------------------------------------------------------------------- bad input


def test_nan_lengths_name_the_element():
    rows = [element(), element(), element()]
    p = MuscleParameters.from_dicts(rows, names=["soleus_r", "gasmed_r", "tibant_r"])
    m = Hill(p)
    L = np.array([0.3, np.nan, 0.3])
    with pytest.raises(ValueError, match=r"element 1 \('gasmed_r'\)"):
        m.linearize(L, np.zeros(3))
    with pytest.raises(ValueError, match=r"L_mt_dot of element 2 \('tibant_r'\)"):
        m.linearize(np.full(3, 0.3), np.array([0.0, 0.0, np.inf]))
    with pytest.raises(ValueError, match="element 0"):
        RigidTendonHill(MuscleParameters.from_dicts(rows)).linearize(
            np.array([np.nan, 0.3, 0.3]), np.zeros(3))
    with pytest.raises(ValueError, match="element 2"):
        m.linearize(np.array([0.3, 0.3, -0.1]), np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        m.linearize(np.full(2, 0.3), np.zeros(2))
    with pytest.raises(ValueError, match="activation of element 0"):
        m.evaluate(np.full(3, 0.3), np.zeros(3), np.array([np.nan, 0.5, 0.5]))


@pytest.mark.parametrize("key,value", [("L_opt", 0.0), ("L_opt", -0.1), ("F_max", 0.0),
                                       ("F_max", np.nan), ("L_slack", -0.01),
                                       ("pennation", 1.6), ("v_max", 0.0)])
def test_bad_parameters_name_the_element(key, value):
    rows = [element(), element(), element()]
    rows[2][key] = value
    with pytest.raises(ValueError, match=r"element 2 \('c'\)"):
        MuscleParameters.from_dicts(rows, names=["a", "b", "c"])
    names_in_rows = [dict(r, name=nm) for r, nm in zip(rows, "xyz", strict=True)]
    with pytest.raises(MuscleInputError, match=r"element 2 \('z'\)"):
        MuscleParameters.from_dicts(names_in_rows)


def test_from_dicts_defaults_and_errors():
    p = MuscleParameters.from_dicts([dict(F_max=10.0, L_opt=0.1, L_slack=0.2, pennation=0.1)])
    assert p.v_max[0] == 10.0 and p.tendon_strain[0] == 0.049 and p.n == 1
    assert p.alpha_opt[0] == 0.1
    with pytest.raises(ValueError, match="lack the key 'L_slack'"):
        MuscleParameters.from_dicts([dict(F_max=10.0, L_opt=0.1, pennation=0.1)])
    with pytest.raises(ValueError):
        p.F_max[0] = 5.0  # read-only arrays


def test_unknown_model_lists_valid_names():
    p = MuscleParameters.from_dicts([element()])
    with pytest.raises(ValueError, match="constant, hill, rigid"):
        get_muscle_model("thelen", p)
    assert set(MODEL_NAMES) == {"constant", "hill", "rigid"}
    assert isinstance(get_muscle_model(" Hill ", p), Hill)
