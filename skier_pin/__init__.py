"""skier-pin: musculoskeletal inverse dynamics and muscle recruitment for a skier.

The method of Holmberg (2012, Linköping Dissertations No. 1437) on open components:
URDF + Pinocchio for the rigid bodies, a vectorized muscle-path module for tendon
lengths and moment arms, Hill-type muscles, and the :mod:`recruitment` package for the
force-sharing problem.

    >>> import skier_pin as sp
    >>> model = sp.load_skier()
    >>> geo = model.muscle_geometry(model.configuration({"knee_angle_r": 0.6}))
"""

from __future__ import annotations

from ._threads import limit_blas_threads

limit_blas_threads()

from .analysis import compare_muscle_models, find_antagonists, study_metrics  # noqa: E402
from .dynamics import ContactSpec  # noqa: E402
from .errors import (  # noqa: E402
    ConfigurationError,
    FrameFailure,
    ModelFileError,
    ReferenceDataError,
    SkierPinError,
    TrialError,
    UnknownNameError,
)
from .model import MuscleGeometry, SkierModel, load_skier  # noqa: E402
from .motion import double_poling, load_angles, load_markers, load_shipped  # noqa: E402
from .scale import scale_skier  # noqa: E402
from .simulate import (  # noqa: E402
    STUDY_STRENGTH,
    FrameSolver,
    Reserves,
    Result,
    simulate,
    study_reserves,
)
from .trial import Trial  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "STUDY_STRENGTH",
    "ContactSpec",
    "FrameSolver",
    "Reserves",
    "Result",
    "Trial",
    "compare_muscle_models",
    "double_poling",
    "find_antagonists",
    "load_angles",
    "load_markers",
    "load_shipped",
    "scale_skier",
    "simulate",
    "study_metrics",
    "study_reserves",
    "ConfigurationError",
    "FrameFailure",
    "ModelFileError",
    "MuscleGeometry",
    "ReferenceDataError",
    "SkierModel",
    "SkierPinError",
    "TrialError",
    "UnknownNameError",
    "load_skier",
]
