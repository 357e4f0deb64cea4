"""OpenSim interoperability: import .osim models, read/write OpenSim files, static optimization.

    >>> from skier_pin.osim import load_osim, static_optimization
    >>> model = load_osim("data/osim/leg.osim")                        # doctest: +SKIP
    >>> res = static_optimization(model, "data/osim/leg.mot", power=2)  # doctest: +SKIP
    >>> res.save("out")   # <name>_StaticOptimization_force.sto / _activation.sto  # +SKIP

Modules: :mod:`.parse` (.osim -> description), :mod:`.builder` (Pinocchio model, URDF),
:mod:`.couplings` (coordinates -> Pinocchio coordinates), :mod:`.paths` (path points and
wrapping), :mod:`.wrapping` / :mod:`.ellipsoid` (wrap objects), :mod:`.functions`,
:mod:`.storage` (.mot/.sto/.trc), :mod:`.kinematics` (OpenSim's filtering and splines),
:mod:`.physiology` / :mod:`.millard` (muscle forces of OpenSim's SO), :mod:`.so`,
:mod:`.trial` (trials for :func:`skier_pin.simulate`), :mod:`.cli`. The importer needs no
``opensim`` package; :mod:`.reference` and :mod:`.bench` (tests, benchmarks) do.
"""

from __future__ import annotations

from .model import OsimModel, import_osim, load_osim
from .parse import OsimSpec, OsimWarning, parse_osim
from .so import StaticOptimizationResult, main_static_opt, static_optimization
from .storage import Storage, read_storage, read_trc, write_sto
from .trial import OsimTrial, trial_from_storage

__all__ = ["OsimModel", "OsimSpec", "OsimTrial", "OsimWarning", "StaticOptimizationResult",
           "Storage", "import_osim", "load_osim", "main_static_opt", "parse_osim",
           "read_storage", "read_trc", "static_optimization", "trial_from_storage",
           "write_sto"]
