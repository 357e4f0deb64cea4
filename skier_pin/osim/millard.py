"""Millard2012EquilibriumMuscle curves (quintic Bezier splines) for the SO physiology force.

A re-implementation of OpenSim 4.6's ``SmoothSegmentedFunctionFactory``
(``createFiberActiveForceLengthCurve`` with curviness 1, ``createFiberForceVelocityCurve``
with the near-vmax points at -0.9 and 0.9) and ``SegmentedQuinticBezierToolkit``
(``calcQuinticBezierCornerControlPoints``; the curve value at x is the Bezier y at the
parameter u solving Bezier x(u) = x; outside the curve's domain it is extended linearly
with its end slopes). The tests compare these curves with ``opensim.ActiveForceLengthCurve``
and ``opensim.ForceVelocityCurve`` (agreement 1e-12).

The damped Millard model (``fiber_damping > 0``, OpenSim's default 0.1) replaces the
ActiveForceLengthCurve's ``minimum_value`` by 0 and the force-velocity slopes at +/- vmax
by 0, as OpenSim does when it builds the muscle. The SO force is
``F_max a f_l(l) f_v(v) cos(phi)`` with OpenSim's fixed-width pennation and minimum fibre
length ``max(min_norm_active_fiber_length L_opt, h / sin(max pennation))``.
"""

from __future__ import annotations

import math
from math import comb
from typing import Any

import numpy as np

_BINOM = [comb(5, k) for k in range(6)]


def corner_control_points(x0, y0, dydx0, x1, y1, dydx1, curviness) -> np.ndarray:
    """SegmentedQuinticBezierToolkit::calcQuinticBezierCornerControlPoints (6 x 2)."""
    root_eps = math.sqrt(np.finfo(float).eps)
    if abs(dydx0 - dydx1) > root_eps:
        xc = (y1 - y0 - x1 * dydx1 + x0 * dydx0) / (dydx0 - dydx1)
    else:
        xc = (x1 + x0) / 2.0
    yc = (xc - x1) * dydx1 + y1
    p = np.zeros((6, 2))
    p[0] = [x0, y0]
    p[5] = [x1, y1]
    p[1] = [x0 + curviness * (xc - x0), y0 + curviness * (yc - y0)]
    p[2] = p[1]
    p[3] = [xc + (1 - curviness) * (x1 - xc), yc + (1 - curviness) * (y1 - yc)]
    p[4] = p[3]
    return p


def _bezier(u: float, c: np.ndarray) -> float:
    v = 1.0 - u
    return sum(_BINOM[k] * v ** (5 - k) * u ** k * c[k] for k in range(6))


def _bezier_d(u: float, c: np.ndarray) -> float:
    v = 1.0 - u
    return sum(5 * comb(4, k) * v ** (4 - k) * u ** k * (c[k + 1] - c[k]) for k in range(5))


class SegmentedCurve:
    """A SmoothSegmentedFunction: Bezier sections + linear extrapolation."""

    def __init__(self, sections: list[np.ndarray], x0, x1, y0, y1, dydx0, dydx1) -> None:
        self.sections = sections
        self.x0, self.x1, self.y0, self.y1 = x0, x1, y0, y1
        self.dydx0, self.dydx1 = dydx0, dydx1

    def __call__(self, x: float) -> float:
        if x < self.x0:
            return self.y0 + self.dydx0 * (x - self.x0)
        if x > self.x1:
            return self.y1 + self.dydx1 * (x - self.x1)
        for p in self.sections:
            if p[0, 0] <= x <= p[5, 0]:
                break
        else:
            p = self.sections[-1]
        xs, ys = p[:, 0], p[:, 1]
        # u with Bezier x(u) = x: safeguarded Newton (x(u) is monotonic on a section)
        lo, hi = 0.0, 1.0
        u = (x - xs[0]) / (xs[5] - xs[0]) if xs[5] > xs[0] else 0.5
        for _ in range(100):
            f = _bezier(u, xs) - x
            if abs(f) < 1e-15:
                break
            if f > 0:
                hi = u
            else:
                lo = u
            d = _bezier_d(u, xs)
            un = u - f / d if d != 0 else 0.5 * (lo + hi)
            if not (lo < un < hi):
                un = 0.5 * (lo + hi)
            if abs(un - u) < 1e-16:
                u = un
                break
            u = un
        return _bezier(u, ys)


def _scale_curviness(c: float) -> float:
    return 0.1 + 0.8 * c


def active_force_length_curve(x0, x1, x2, x3, ylow, dydx, curviness=1.0) -> SegmentedCurve:
    c = _scale_curviness(curviness)
    x_delta = 0.05 * x2  # half the width of the sarcomere
    xs = x2 - x_delta
    y0, dydx0 = 0.0, 0.0
    y1 = 1.0 - dydx * (xs - x1)
    dydx01 = 1.25 * (y1 - y0) / (x1 - x0)
    x01 = x0 + 0.5 * (x1 - x0)
    y01 = y0 + 0.5 * (y1 - y0)
    x1s = x1 + 0.5 * (xs - x1)
    y1s = y1 + 0.5 * (1.0 - y1)
    dydx1s = dydx
    y2, dydx2 = 1.0, 0.0
    y3, dydx3 = 0.0, 0.0
    x23 = (x2 + x_delta) + 0.5 * (x3 - (x2 + x_delta))
    y23 = y2 + 0.5 * (y3 - y2)
    dydx23 = (y3 - y2) / ((x3 - x_delta) - (x2 + x_delta))
    secs = [corner_control_points(x0, ylow, dydx0, x01, y01, dydx01, c),
            corner_control_points(x01, y01, dydx01, x1s, y1s, dydx1s, c),
            corner_control_points(x1s, y1s, dydx1s, x2, y2, dydx2, c),
            corner_control_points(x2, y2, dydx2, x23, y23, dydx23, c),
            corner_control_points(x23, y23, dydx23, x3, ylow, dydx3, c)]
    return SegmentedCurve(secs, x0, x3, ylow, ylow, 0.0, 0.0)


def force_velocity_curve(fmaxE, dydxC, dydxNearC, dydxIso, dydxE, dydxNearE, conc, ecc
                         ) -> SegmentedCurve:
    cC, cE = _scale_curviness(conc), _scale_curviness(ecc)
    xC, yC = -1.0, 0.0
    xNearC = -0.9
    yNearC = yC + 0.5 * dydxNearC * (xNearC - xC) + 0.5 * dydxC * (xNearC - xC)
    xIso, yIso = 0.0, 1.0
    xE, yE = 1.0, fmaxE
    xNearE = 0.9
    yNearE = yE + 0.5 * dydxNearE * (xNearE - xE) + 0.5 * dydxE * (xNearE - xE)
    secs = [corner_control_points(xC, yC, dydxC, xNearC, yNearC, dydxNearC, cC),
            corner_control_points(xNearC, yNearC, dydxNearC, xIso, yIso, dydxIso, cC),
            corner_control_points(xIso, yIso, dydxIso, xNearE, yNearE, dydxNearE, cE),
            corner_control_points(xNearE, yNearE, dydxNearE, xE, yE, dydxE, cE)]
    return SegmentedCurve(secs, xC, xE, yC, yE, dydxC, dydxE)


class MillardCurves:
    """The SO active force of one Millard2012EquilibriumMuscle (see the module doc)."""

    def __init__(self, m: dict[str, Any]) -> None:
        curves = m.get("curves", {})
        fal = dict(curves.get("ActiveForceLengthCurve", {}))
        fv = dict(curves.get("ForceVelocityCurve", {}))
        damped = float(m.get("fiber_damping", 0.1)) > 0.0
        if damped:
            fal["minimum_value"] = 0.0
            fv["concentric_slope_at_vmax"] = 0.0
            fv["eccentric_slope_at_vmax"] = 0.0
        self.fal = active_force_length_curve(
            fal.get("min_norm_active_fiber_length", 0.47 - 0.0259),
            fal.get("transition_norm_fiber_length", 0.73), 1.0,
            fal.get("max_norm_active_fiber_length", 1.8123),
            fal.get("minimum_value", 0.1), fal.get("shallow_ascending_slope", 0.8616), 1.0)
        self.fv = force_velocity_curve(
            fv.get("max_eccentric_velocity_force_multiplier", 1.4),
            fv.get("concentric_slope_at_vmax", 0.0), fv.get("concentric_slope_near_vmax", 0.25),
            fv.get("isometric_slope", 5.0), fv.get("eccentric_slope_at_vmax", 0.0),
            fv.get("eccentric_slope_near_vmax", 0.15), fv.get("concentric_curviness", 0.6),
            fv.get("eccentric_curviness", 0.9))
        self.fmax = float(m["max_isometric_force"])
        self.lopt = float(m["optimal_fiber_length"])
        self.ls = float(m["tendon_slack_length"])
        self.vmax = float(m["max_contraction_velocity"])
        alpha = float(m["pennation_angle_at_optimal"])
        self.h = self.lopt * math.sin(alpha)
        maxp = float(m.get("maximum_pennation_angle", math.acos(0.1)))
        pen_min = self.h / math.sin(maxp) if maxp > 1e-14 else 0.01 * self.lopt
        self.lmin = max(1e-12, fal.get("min_norm_active_fiber_length", 0.47 - 0.0259)
                        * self.lopt, pen_min)
        self.pen_min, self.maxp = pen_min, maxp
        self.min_act = float(m.get("minimum_activation", 0.01))

    def active_force(self, L: float, Ldot: float, a: float = 1.0) -> float:
        along = L - self.ls
        # fixed-width pennation model (its own minimum: at the maximum pennation angle)
        if along >= self.pen_min * math.cos(self.maxp):
            lce = math.sqrt(self.h * self.h + along * along)
        else:
            lce = self.pen_min
        if lce > self.h:
            s = self.h / lce
            phi = math.asin(s) if s < math.sin(self.maxp) else self.maxp
        else:
            phi = self.maxp
        c = math.cos(phi)
        if lce <= self.lmin:
            return 0.0
        ca = min(max(a, self.min_act), 1.0)
        vN = Ldot * c / (self.lopt * self.vmax)
        return self.fmax * ca * self.fal(lce / self.lopt) * self.fv(vN) * c
