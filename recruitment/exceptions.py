"""One exception hierarchy for :mod:`recruitment`.

Every error derives from :class:`RecruitmentError`, so ``except rc.RecruitmentError`` catches
everything this package raises on purpose. Errors about the caller's input additionally derive
from the matching builtin (:class:`ValueError`, :class:`KeyError`) so that generic handlers keep
working.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "InfeasibleError",
    "ProblemShapeError",
    "RecruitmentError",
    "SolverError",
    "SolverNotFoundError",
]


class RecruitmentError(Exception):
    """Base class of every error raised by :mod:`recruitment`."""


class ProblemShapeError(RecruitmentError, ValueError):
    """An input array has the wrong shape, is not finite, or violates a sign rule.

    Attributes:
        argument: name of the offending argument (``"A"``, ``"lower"``, ...).
    """

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class SolverNotFoundError(RecruitmentError, KeyError):
    """The requested solver name is unknown or not installed.

    Attributes:
        name: the name that was asked for.
        available: the names that would have been accepted.
    """

    def __init__(self, name: str, available: Sequence[str]) -> None:
        self.name = name
        self.available = tuple(available)
        super().__init__(f"unknown solver {name!r}; available solvers: {', '.join(self.available)}")

    def __str__(self) -> str:  # KeyError would print the repr of the message otherwise
        return str(self.args[0])


class SolverError(RecruitmentError):
    """A numerical solver failed on a problem that is feasible (not an infeasibility)."""


class InfeasibleError(RecruitmentError):
    """No activations within their bounds (and free variables within theirs) satisfy the equations.

    The diagnosis comes from a phase-1 linear program that minimizes the largest equation
    residual ``‖A a + B λ − b‖∞`` subject to all bounds, in the caller's units.

    Attributes:
        shortfall: the minimal achievable ``‖A a + B λ − b‖∞`` (> 0).
        rows: indices of the rows whose residual reaches ``shortfall`` at the phase-1 optimum,
            largest first.
        row_names: their names (``"row <i>"`` when no names were given).
        residual: the phase-1 residual ``A a + B λ − b`` (k,), signed: negative means the
            actuators cannot reach ``b_i`` from below, positive that they overshoot it.
        x: the phase-1 activations (n,), closest to feasibility in the ∞-norm.
        free: the phase-1 free variables (m,).
    """

    def __init__(
        self,
        shortfall: float,
        rows: Sequence[int],
        row_names: Sequence[str],
        residual: np.ndarray,
        x: np.ndarray,
        free: np.ndarray,
        b: np.ndarray,
    ) -> None:
        self.shortfall = float(shortfall)
        self.rows = tuple(int(i) for i in rows)
        self.row_names = tuple(row_names)
        self.residual = residual
        self.x = x
        self.free = free
        parts = []
        for i, name in zip(self.rows[:5], self.row_names[:5], strict=False):
            parts.append(
                f"{name!r} (row {i}): residual {residual[i]:+.6g} "
                f"(required {b[i]:.6g}, best reachable {b[i] + residual[i]:.6g})"
            )
        more = f" and {len(self.rows) - 5} more" if len(self.rows) > 5 else ""
        super().__init__(
            "infeasible: no activations within bounds satisfy A a + B λ = b; the minimal "
            f"‖A a + B λ − b‖∞ is {self.shortfall:.6g}, reached in " + "; ".join(parts) + more
        )
