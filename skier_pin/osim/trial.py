"""Trials for imported OpenSim models (no free-flyer root), for :func:`skier_pin.simulate`.

:class:`skier_pin.trial.Trial` assumes a 7-number root block in ``q`` (free-flyer position
and quaternion). An imported OpenSim model has none (its root is welded to ground, or its
six root coordinates are ordinary coordinates), so :class:`OsimTrial` is the same dataclass
with ``q`` holding only the model's independent coordinates; everything the frame loop
reads (``q``, ``v``, ``a``, ``time``, ``pole_force``, ``external``) is unchanged.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..errors import TrialError
from ..trial import Trial
from .kinematics import motion_from_storage
from .storage import read_storage


@dataclass
class OsimTrial(Trial):
    """A :class:`Trial` whose ``q`` has no root block (``q.shape[1] == len(joint_names)``)."""

    def __post_init__(self) -> None:
        self.time = np.asarray(self.time, float)
        n = len(self.time)
        if n < 1:
            raise TrialError(f"trial {self.name!r}: no frames")
        if n > 1 and np.any(np.diff(self.time) <= 0):
            k = int(np.flatnonzero(np.diff(self.time) <= 0)[0]) + 1
            raise TrialError(f"trial {self.name!r}: time is not increasing at sample {k}")
        nj = len(self.joint_names)
        for label in ("q", "v", "a"):
            arr = np.asarray(getattr(self, label), float)
            if arr.ndim != 2 or arr.shape != (n, nj):
                raise TrialError(f"trial {self.name!r}: {label} must have shape ({n}, {nj}) "
                                 f"(one column per coordinate), got {arr.shape}")
            bad = np.argwhere(~np.isfinite(arr))
            if len(bad):
                r, c = bad[0]
                raise TrialError(f"trial {self.name!r}: {label} is not finite at sample {r}, "
                                 f"coordinate {self.joint_names[c]}")
            setattr(self, label, arr)
        if self.pole_force is not None:
            raise TrialError(f"trial {self.name!r}: an imported OpenSim model has no poles")
        for frame, f in self.external.items():
            f = np.asarray(f, float)
            if f.shape != (n, 3):
                raise TrialError(f"trial {self.name!r}: external force at {frame!r} must be "
                                 f"({n}, 3), got {f.shape}")
            self.external[frame] = f


def trial_from_storage(model, path: str | os.PathLike[str], filter_hz: float | None = None,
                       name: str | None = None) -> OsimTrial:
    """An :class:`OsimTrial` from a coordinates file, differentiated as OpenSim does."""
    st = read_storage(path)
    mo = motion_from_storage(model, st, filter_hz)
    return OsimTrial(name=name or os.path.basename(str(path)), time=mo.time, q=mo.q, v=mo.v,
                     a=mo.a, joint_names=list(model.joint_names),
                     metadata={"source": str(path), "filter_hz": filter_hz})
