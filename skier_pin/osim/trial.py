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

from ..errors import TrialError
from ..trial import Trial
from .kinematics import motion_from_storage
from .storage import read_storage


@dataclass
class OsimTrial(Trial):
    """A :class:`Trial` whose ``q`` has no root block (``q.shape[1] == len(joint_names)``)."""

    root_nq: int = 0

    def __post_init__(self) -> None:
        if self.pole_force is not None:
            raise TrialError(f"trial {self.name!r}: an imported OpenSim model has no poles")
        super().__post_init__()
        nj = len(self.joint_names)
        for label in ("v", "a"):  # no root block: one velocity per coordinate
            arr = getattr(self, label)
            if arr.shape[1] != nj:
                raise TrialError(f"trial {self.name!r}: {label} must have {nj} columns (one per "
                                 f"coordinate), got shape {arr.shape}")


def trial_from_storage(model, path: str | os.PathLike[str], filter_hz: float | None = None,
                       name: str | None = None) -> OsimTrial:
    """An :class:`OsimTrial` from a coordinates file, differentiated as OpenSim does."""
    st = read_storage(path)
    mo = motion_from_storage(model, st, filter_hz)
    return OsimTrial(name=name or os.path.basename(str(path)), time=mo.time, q=mo.q, v=mo.v,
                     a=mo.a, joint_names=list(model.joint_names),
                     metadata={"source": str(path), "filter_hz": filter_hz})
