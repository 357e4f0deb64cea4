r"""Force normalization for decomposed muscles (seed section 3.6; Holmberg & Klarbring 2012).

Large models split an anatomical muscle of strength ``N`` into elements of strengths ``N_j``
(``Σ_j N_j = N``) with (nearly) identical paths. Each element gets an activation
``a_j = F_j / N_j``. The question is which weights ``w_j`` in ``Σ_j w_j a_j^p`` make the
decomposed model recruit the anatomical muscle exactly as the undecomposed one.

Derivation (polynomial criterion, ``1 < p < ∞``). Write the elements' cost with normalizing
factors ``M_j`` as ``Σ_j (F_j / M_j)^p``. For a fixed total ``F = Σ_j F_j`` (the equations of
motion only see the total, the paths being identical) the optimal split solves
``min Σ (F_j/M_j)^p  s.t.  Σ F_j = F``; stationarity ``p F_j^{p-1} M_j^{-p} = ν`` gives
``F_j ∝ M_j^{p/(p-1)}``, i.e. ``F_j = F M_j^{p/(p-1)} / S`` with ``S = Σ_j M_j^{p/(p-1)}``, and the
elements' cost sums to

.. math:: Σ_j (F_j/M_j)^p = F^p S^{-p} Σ_j M_j^{p/(p-1)} = F^p S^{1-p}.

The undecomposed muscle costs ``(F/N)^p``; equality for every ``F`` needs ``S^{1-p} = N^{-p}``,
i.e. ``S = N^{p/(p-1)}``, and force sharing in proportion to strength (``F_j ∝ N_j``, so every
element has the same activation as the anatomical muscle) needs ``M_j^{p/(p-1)} ∝ N_j``. Both hold
for

.. math:: M_j = N (N_j / N)^{(p-1)/p}.

In terms of activations ``(F_j/M_j)^p = (N_j/M_j)^p a_j^p``, so the weight on ``a_j^p`` is

.. math:: w_j = (N_j / M_j)^p = N_j / N,

the element's share of the anatomical strength -- the same for every finite ``p``, although the
normalizing *forces* ``M_j`` depend on ``p`` (which is the seed's remark that they "depend on the
degree of the polynomial").

``p = 1``: every split of ``F`` costs ``Σ (N_j/N) a_j = Σ F_j / N = F/N``, as the undecomposed
muscle; the split inside the muscle is then not unique (as for any LP tie), the total is.

Min/max (``p = ∞``): ``max_j F_j/M_j`` with ``M_j = N_j`` (weights 1 on ``a_j``) already behaves
as expected: all elements of a muscle carry the same activation, which equals the undecomposed
activation (the seed: "any decomposition ... that sums to the original value"). The AnyBody
``MinMax(aux)`` quadratic term is *not* decomposition invariant with weights 1; there is no single
weight that makes both terms invariant.

The "natural" choice criticized by the seed -- normalize every element by its own strength,
``M_j = N_j`` -- gives weights 1 for every criterion; :func:`element_weights` returns it, to show
the effect (for ``p > 1`` the decomposed muscle's total force then changes).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .criteria import MinMax, Polynomial

__all__ = ["decomposition_factors", "decomposition_weights", "element_weights"]


def _power(p: float | Polynomial | MinMax) -> float:
    if isinstance(p, Polynomial):
        return p.p
    if isinstance(p, MinMax):
        return math.inf
    p = float(p)
    if math.isnan(p) or p < 1.0:
        raise ValueError(f"p must be >= 1 (or math.inf for min/max), got {p!r}")
    return p


def _strengths_and_totals(
    strengths: Sequence[float] | np.ndarray, groups: Sequence[Any] | np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    N = np.asarray(strengths, dtype=float)
    if N.ndim != 1:
        raise ValueError(f"strengths must be 1-D (n,), got shape {N.shape}")
    if not np.all(np.isfinite(N)) or np.any(N <= 0.0):
        raise ValueError("strengths must be finite and > 0")
    if groups is None:
        return N, N.copy()
    labels = list(groups)
    if len(labels) != N.size:
        raise ValueError(f"groups must have one label per element ({N.size}), got {len(labels)}")
    total: dict[Any, float] = {}
    for label, s in zip(labels, N, strict=True):
        total[label] = total.get(label, 0.0) + float(s)
    return N, np.array([total[label] for label in labels])


def decomposition_weights(
    strengths: Sequence[float] | np.ndarray,
    groups: Sequence[Any] | np.ndarray | None,
    p: float | Polynomial | MinMax,
) -> np.ndarray:
    """Weights ``w_j`` on ``a_j^p`` that make a decomposed muscle behave as the anatomical one.

    Args:
        strengths: element strengths ``N_j`` (n,) [N], > 0.
        groups: anatomical-muscle label of every element (n,), any hashable; elements with the
            same label form one muscle of strength ``N = Σ N_j``. ``None``: every element is its
            own muscle (all weights 1).
        p: the criterion's power (``float >= 1``; ``math.inf`` for min/max), or the criterion.

    Returns:
        ``w`` (n,): ``N_j / N`` for finite ``p``, 1 for min/max. Use as ``weights=`` of
        :func:`recruitment.solve` with activations ``a_j = F_j / N_j`` (columns ``A_j = r N_j``).
        See the module docstring for the derivation.
    """
    N_j, N = _strengths_and_totals(strengths, groups)
    if math.isinf(_power(p)):
        return np.ones_like(N_j)
    return N_j / N


def decomposition_factors(
    strengths: Sequence[float] | np.ndarray,
    groups: Sequence[Any] | np.ndarray | None,
    p: float | Polynomial | MinMax,
) -> np.ndarray:
    """The normalizing forces ``M_j = N (N_j/N)^{(p-1)/p}`` [N] of the force form ``Σ (F_j/M_j)^p``.

    Equivalent to :func:`decomposition_weights` (``w_j = (N_j/M_j)^p``); ``M_j = N_j`` for
    min/max. Given for comparison with Holmberg & Klarbring (2012).
    """
    N_j, N = _strengths_and_totals(strengths, groups)
    q = _power(p)
    if math.isinf(q):
        return N_j.copy()
    return N * (N_j / N) ** ((q - 1.0) / q)


def element_weights(strengths: Sequence[float] | np.ndarray) -> np.ndarray:
    """Plain per-element normalization (``M_j = N_j``): weights 1 for every element.

    This is the "natural choice" of the seed (normalizing factors that sum to the anatomical
    strength); with a polynomial criterion (``p > 1``) it changes the decomposed muscle's total
    force. Provided to demonstrate that effect.
    """
    N_j, _ = _strengths_and_totals(strengths, None)
    return np.ones_like(N_j)
