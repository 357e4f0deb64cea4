"""Recruitment criteria: what "the most economical" set of activations means.

A criterion is a small frozen dataclass; the solver dispatches on its type. All criteria act on
the activations ``a`` (n,) with per-element weights ``w`` (n,), ``w > 0``:

=====================  ============================================  =========================
criterion              minimized                                      problem class
=====================  ============================================  =========================
``Polynomial(p)``      ``Σ w_i |a_i|^p`` (= ``Σ w_i a_i^p`` for a ≥ 0)  LP (p = 1), QP (p = 2),
                                                                      sequential QP otherwise
``Linear()``           ``Polynomial(1)``                              LP
``Quadratic()``        ``Polynomial(2)``                              QP
``MinMax()``           ``max_i w_i a_i``, then lexicographically the    sequence of LPs
                       sub-maximal elements (Damsgaard et al. 2001)
``MinMax(aux=ε)``      ``β + (ε/2) Σ w_i a_i²`` s.t. ``w_i a_i ≤ β``     QP (AnyBody "MinMaxAux")
=====================  ============================================  =========================

Free variables λ (contact forces, reserve actuators) cost nothing unless ``free_cost`` c ≥ 0 is
given: then ``Σ c_j λ_j²`` is added for QP-type criteria (``Polynomial(p > 1)``, ``MinMax(aux>0)``)
and ``Σ c_j |λ_j|`` for LP-type ones (``Polynomial(1)``, strict ``MinMax``), so that every
problem stays in its class.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union

__all__ = ["Criterion", "Linear", "MinMax", "Polynomial", "Quadratic", "is_lp"]


@dataclass(frozen=True)
class Polynomial:
    """Polynomial criterion ``Σ w_i |a_i|^p`` for a real power ``p ≥ 1`` (seed eq. 33).

    With activations ``a_i = F_i / N_i`` and weights 1 this is ``Σ (F_i/N_i)^p``. ``p = 1`` is an
    LP, ``p = 2`` a single QP, any other ``p`` is solved by a Newton / sequential-QP method.
    """

    p: float

    def __post_init__(self) -> None:
        p = float(self.p)
        if not math.isfinite(p) or p < 1.0:
            raise ValueError(f"Polynomial: p must be a finite real >= 1, got {self.p!r}")
        object.__setattr__(self, "p", p)


@dataclass(frozen=True)
class MinMax:
    """Min/max (minimum fatigue) criterion ``max_i w_i a_i`` (seed eqs. 28, 30, 32).

    Attributes:
        aux: 0 for the strict criterion, solved as an LP and then iterated over the
            sub-maximal elements until every activation is determined (the result is the unique
            lexicographic min/max point). ``aux = ε > 0`` gives AnyBody's *MinMaxAux*:
            minimize ``β + (ε/2) Σ w_i a_i²`` subject to ``w_i a_i ≤ β`` -- one strictly convex
            QP in ``a`` whose solution is unique without iteration but differs from the strict
            one by O(ε).
    """

    aux: float = 0.0

    def __post_init__(self) -> None:
        aux = float(self.aux)
        if not math.isfinite(aux) or aux < 0.0:
            raise ValueError(f"MinMax: aux must be a finite real >= 0, got {self.aux!r}")
        object.__setattr__(self, "aux", aux)


def Linear() -> Polynomial:  # noqa: N802 -- reads like a class, as in the criterion table
    """The linear criterion ``Σ w_i a_i``, i.e. ``Polynomial(1)`` (an LP)."""
    return Polynomial(1.0)


def Quadratic() -> Polynomial:  # noqa: N802
    """The quadratic criterion ``Σ w_i a_i²``, i.e. ``Polynomial(2)`` (one QP)."""
    return Polynomial(2.0)


Criterion = Union[Polynomial, MinMax]  # noqa: UP007 -- a runtime alias, kept explicit


def is_lp(criterion: Criterion) -> bool:
    """True when the criterion is solved as linear program(s): ``Polynomial(1)``, strict MinMax."""
    if isinstance(criterion, Polynomial):
        return criterion.p == 1.0
    if isinstance(criterion, MinMax):
        return criterion.aux == 0.0
    raise TypeError(
        f"criterion must be rc.Polynomial(p), rc.MinMax(aux), rc.Linear() or rc.Quadratic(); "
        f"got {criterion!r}"
    )
