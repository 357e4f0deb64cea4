"""The skier model: URDF (Pinocchio) + muscle file, loaded and validated.

``load_skier()`` loads the shipped model in ``urdf/``; ``load_skier(urdf=..., muscles=...)``
loads any athlete's files written in the same formats (see :mod:`skier_pin.build`).
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .couplings import Couplings
from .errors import ModelFileError, UnknownNameError
from .paths import MusclePaths, PathState

PACKAGE_ROOT = Path(__file__).resolve().parent
DEFAULT_DIR = PACKAGE_ROOT.parent / "urdf"


def default_model_dir() -> Path:
    """Folder of the shipped model (``urdf/`` next to the package, or $SKIER_PIN_MODEL)."""
    env = os.environ.get("SKIER_PIN_MODEL")
    return Path(env) if env else DEFAULT_DIR


class MuscleGeometry(NamedTuple):
    """Geometry of every element at one state, in independent coordinates.

    Attributes:
        length: musculotendon length L [m], (n_muscles,).
        speed: lengthening speed dL/dt [m/s], (n_muscles,) (zeros if no velocity given).
        moment_arm: R = -dL/dq [m] (or [m/m] for translations), (n_muscles, nv);
            rows follow ``model.muscle_names``, columns ``model.coordinate_names``.
    """

    length: np.ndarray
    speed: np.ndarray
    moment_arm: np.ndarray


@dataclass(frozen=True)
class MuscleTable:
    """Per-element parameters as arrays (rows follow ``muscle_names``)."""

    F_max: np.ndarray
    L_opt: np.ndarray
    L_slack: np.ndarray
    pennation: np.ndarray
    v_max: np.ndarray


_FORBIDDEN_XML = re.compile(rb"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)


def check_xml_safe(path: Path) -> bytes:
    """Read an XML file, refusing DTDs and entities (no entity expansion, ever)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ModelFileError(path, f"cannot read file: {exc.strerror}") from exc
    m = _FORBIDDEN_XML.search(raw)
    if m:
        line = raw[: m.start()].count(b"\n") + 1
        raise ModelFileError(path, f"line {line}: DOCTYPE/ENTITY declarations are not allowed "
                             "(entity expansion is disabled)")
    import xml.etree.ElementTree as ET

    try:
        ET.fromstring(raw)
    except ET.ParseError as exc:
        raise ModelFileError(path, f"malformed XML: {exc}") from exc
    return raw


def validate_urdf(path: Path) -> None:
    """Validate a URDF with yourdfpy; errors name the file and the element."""
    raw = check_xml_safe(path)
    import xml.etree.ElementTree as ET

    root = ET.fromstring(raw)
    if root.tag != "robot":
        raise ModelFileError(path, f"root element is <{root.tag}>, expected <robot>")
    links = [e.get("name") for e in root.findall("link")]
    if len(set(links)) != len(links):
        dup = sorted({n for n in links if links.count(n) > 1})
        raise ModelFileError(path, "duplicate link names", ", ".join(dup[:5]))
    for j in root.findall("joint"):
        jn = j.get("name")
        for tag in ("parent", "child"):
            e = j.find(tag)
            if e is None or e.get("link") not in links:
                raise ModelFileError(
                    path, f"<{tag}> link {None if e is None else e.get('link')!r} does not "
                    "exist", f"joint {jn}")
        for tag in ("origin", "axis"):
            e = j.find(tag)
            for attr in ("xyz", "rpy"):
                if e is not None and e.get(attr) is not None:
                    try:
                        vals = [float(x) for x in e.get(attr).split()]
                    except ValueError:
                        vals = []
                    if len(vals) != 3 or not all(math.isfinite(x) for x in vals):
                        raise ModelFileError(path, f"<{tag} {attr}=...> must be three finite "
                                             f"numbers, got {e.get(attr)!r}", f"joint {jn}")
    for link in root.findall("link"):
        mass = link.find("inertial/mass")
        if mass is not None:
            try:
                ok = float(mass.get("value")) >= 0
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ModelFileError(path, f"mass {mass.get('value')!r} must be >= 0",
                                     f"link {link.get('name')}")
    try:
        import yourdfpy

        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False)
    except Exception as exc:  # yourdfpy raises assorted exceptions on bad files
        raise ModelFileError(path, f"yourdfpy could not parse the URDF: {exc}") from exc
    if not urdf.validate():
        raise ModelFileError(path, "yourdfpy validation failed (see log for details)")


_REQUIRED = ("name", "group", "path", "F_max", "L_opt", "L_slack")


def read_muscle_file(path: Path) -> dict[str, Any]:
    """Read and check a muscle file (keys, numbers, unique names)."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ModelFileError(path, f"cannot read file: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise ModelFileError(path, f"invalid JSON at line {exc.lineno}: {exc.msg}") from exc
    if not isinstance(doc, dict) or "muscles" not in doc:
        raise ModelFileError(path, "expected an object with a 'muscles' list")
    seen: set[str] = set()
    for k, mus in enumerate(doc["muscles"]):
        name = mus.get("name", f"#{k}") if isinstance(mus, dict) else f"#{k}"
        if not isinstance(mus, dict):
            raise ModelFileError(path, "each muscle must be an object", name)
        for key in _REQUIRED:
            if key not in mus:
                raise ModelFileError(path, f"missing key {key!r}", name)
        if name in seen:
            raise ModelFileError(path, "duplicate muscle name", name)
        seen.add(name)
        for key in ("F_max", "L_opt"):
            v = mus[key]
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ModelFileError(path, f"{key} must be a positive number, got {v!r}", name)
        v = mus["L_slack"]
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ModelFileError(path, f"L_slack must be a number >= 0, got {v!r}", name)
    return doc


class SkierModel:
    """A musculoskeletal model: Pinocchio rigid bodies + muscle elements + couplings.

    Attributes:
        model, data: Pinocchio model (free-flyer root) and its workspace.
        couplings: :class:`Couplings` (independent <-> full coordinates).
        paths: :class:`MusclePaths` (vectorized path geometry).
        coordinate_names: names of the independent velocity coordinates (root first).
        muscle_names, muscle_groups, muscle_sides: per element.
    """

    def __init__(self, urdf: str | os.PathLike[str], muscles: str | os.PathLike[str]) -> None:
        urdf_path, muscles_path = Path(urdf), Path(muscles)
        validate_urdf(urdf_path)
        doc = read_muscle_file(muscles_path)
        try:
            pm = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
        except Exception as exc:  # pinocchio raises std::invalid_argument etc.
            raise ModelFileError(urdf_path, f"Pinocchio could not build the model: {exc}") \
                from exc
        couplings = Couplings(pm, doc.get("couplings", []), str(muscles_path))
        paths = MusclePaths(pm, doc["muscles"], str(muscles_path))
        self._setup(pm, couplings, paths, doc, urdf_path, muscles_path)

    @classmethod
    def from_parts(cls, model: pin.Model, couplings: Any, paths: Any, document: dict[str, Any],
                   urdf_path: Path, muscles_path: Path) -> SkierModel:
        """A model from already-built parts (used by importers such as ``load_osim``).

        ``couplings`` and ``paths`` must offer the interfaces of :class:`Couplings` and
        :class:`MusclePaths`; ``document`` the muscle file's keys (``muscles`` with
        F_max, L_opt, L_slack, pennation, v_max, group; ``coordinates``; ``contacts``).
        """
        self = cls.__new__(cls)
        self._setup(model, couplings, paths, document, Path(urdf_path), Path(muscles_path))
        return self

    def _setup(self, pm: pin.Model, couplings: Any, paths: Any, doc: dict[str, Any],
               urdf_path: Path, muscles_path: Path) -> None:
        self.urdf_path, self.muscles_path = urdf_path, muscles_path
        self.document = doc
        self.model = pm
        self.data = pm.createData()
        self.couplings = couplings
        self.paths = paths
        mus = doc["muscles"]
        self.muscle_names = [m["name"] for m in mus]
        self.muscle_groups = [m["group"] for m in mus]
        self.muscle_sides = [m.get("side", "") for m in mus]
        self.lower_body = np.array([bool(m.get("lower_body", False)) for m in mus])
        self.parameters = MuscleTable(
            F_max=np.array([m["F_max"] for m in mus], float),
            L_opt=np.array([m["L_opt"] for m in mus], float),
            L_slack=np.array([m["L_slack"] for m in mus], float),
            pennation=np.array([m.get("pennation", 0.0) for m in mus], float),
            v_max=np.array([m.get("v_max", 10.0) for m in mus], float),
        )
        self.metadata = doc.get("metadata", {})
        self.coordinate_names = self.couplings.coordinate_names
        self.joint_names = self.couplings.independent_joints
        ranges = {c["name"]: (c["lower"], c["upper"]) for c in doc.get("coordinates", [])}
        self.lower = np.array([ranges.get(n, (-math.pi, math.pi))[0] for n in self.joint_names])
        self.upper = np.array([ranges.get(n, (-math.pi, math.pi))[1] for n in self.joint_names])
        self._frame_ids = {f.name: k for k, f in enumerate(self.model.frames)}

    # ------------------------------------------------------------------ sizes
    @property
    def n_muscles(self) -> int:
        return len(self.muscle_names)

    @property
    def n_segments(self) -> int:
        """Rigid segments: links with mass (massless helper links excluded)."""
        return sum(1 for link in self._links() if link[1] > 0.0)

    @property
    def nq(self) -> int:
        return self.couplings.nq

    @property
    def nv(self) -> int:
        return self.couplings.nv

    @property
    def total_mass(self) -> float:
        return float(sum(i.mass for i in self.model.inertias))

    def _links(self) -> list[tuple[str, float]]:
        import xml.etree.ElementTree as ET

        root = ET.fromstring(self.urdf_path.read_bytes())
        out = []
        for link in root.findall("link"):
            m = link.find("inertial/mass")
            out.append((link.get("name"), float(m.get("value")) if m is not None else 0.0))
        return out

    # ------------------------------------------------------------------ coordinates
    def neutral(self) -> np.ndarray:
        """Independent configuration: all joints 0 (clipped into range), feet on z = 0."""
        q = np.zeros(self.nq)
        ref = self.metadata.get("root_reference_pos", [0.0, 0.0, 1.0])
        foot = self.metadata.get("foot_bottom_z_at_reference_m", 0.0)
        q[:3] = [0.0, 0.0, ref[2] - foot]
        q[6] = 1.0
        q[7:] = np.clip(0.0, self.lower, self.upper)
        return q

    def configuration(self, values: dict[str, float] | None = None,
                      root_position: Any = None, root_quaternion: Any = None) -> np.ndarray:
        """Independent configuration from joint values by name; the rest neutral.

        Args:
            values: joint name -> value [rad] or [m].
            root_position: root origin in the world [m] (default: neutral, feet on ground).
            root_quaternion: root orientation (x, y, z, w) (default identity).
        """
        q = self.neutral()
        for name, val in (values or {}).items():
            if name not in self.joint_names:
                raise UnknownNameError("coordinate", name, self.joint_names)
            q[7 + self.joint_names.index(name)] = float(val)
        if root_position is not None:
            q[:3] = root_position
        if root_quaternion is not None:
            quat = np.asarray(root_quaternion, float)
            q[3:7] = quat / np.linalg.norm(quat)
        return q

    def random_configuration(self, rng: np.random.Generator, root: bool = True) -> np.ndarray:
        """Joints uniform in their ranges; with ``root``, a random root placement too."""
        q = self.neutral()
        q[7:] = rng.uniform(self.lower, self.upper)
        if root:
            q[:3] += rng.normal(0.0, 0.2, 3)
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
        return q

    def coordinate_index(self, name: str) -> int:
        """Column of ``name`` in velocity-like vectors and moment arms."""
        if name not in self.coordinate_names:
            raise UnknownNameError("coordinate", name, self.coordinate_names)
        return self.coordinate_names.index(name)

    def muscle_index(self, name: str) -> int:
        if name not in self.muscle_names:
            raise UnknownNameError("muscle", name, self.muscle_names)
        return self.muscle_names.index(name)

    def frame_id(self, name: str) -> int:
        if name not in self._frame_ids:
            raise UnknownNameError("frame", name, list(self._frame_ids))
        return self._frame_ids[name]

    def full_configuration(self, q: np.ndarray) -> np.ndarray:
        return self.couplings.expand_q(q)

    # ------------------------------------------------------------------ geometry
    def path_state(self, q: np.ndarray, v: np.ndarray | None = None,
                   jacobian: bool = True) -> PathState:
        """Geometry in full coordinates (see :class:`~skier_pin.paths.PathState`)."""
        qf = self.couplings.expand_q(q)
        vf = None if v is None else self.couplings.expand_v(q, v)
        return self.paths.compute(self.data, qf, vf, jacobian=jacobian)

    def muscle_geometry(self, q: np.ndarray, v: np.ndarray | None = None) -> MuscleGeometry:
        """Lengths, lengthening speeds and moment arms at (q, v) (independent coordinates)."""
        st = self.path_state(q, v)
        g = self.couplings.jacobian(q)
        moment_arm = -(g.T @ st.dldq.T).T
        speed = st.speed if st.speed is not None else np.zeros(self.n_muscles)
        return MuscleGeometry(st.length, speed, moment_arm)

    # ------------------------------------------------------------------ output
    def summary(self) -> dict[str, Any]:
        """Counts and sizes (what ``skier-pin`` prints for a model)."""
        return {
            "urdf": str(self.urdf_path),
            "muscles_file": str(self.muscles_path),
            "n_muscles": self.n_muscles,
            "n_groups": len(set(self.muscle_groups)),
            "n_segments": self.n_segments,
            "n_links": len(self._links()),
            "n_coordinates": self.nv,
            "n_joints_full": self.model.njoints - 1,
            "n_couplings": len(self.couplings.couplings),
            "nq_full": self.model.nq,
            "nv_full": self.model.nv,
            "total_mass_kg": round(self.total_mass, 4),
            "standing_height_m": self.metadata.get("standing_height_m"),
            "pole_length_m": self.metadata.get("pole_length_m"),
            "n_lower_body_muscles": int(self.lower_body.sum()),
        }

    def save(self, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
        """Copy this model's files into ``out_dir`` (atomically, file by file)."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {}
        for key, src in (("urdf", self.urdf_path), ("muscles", self.muscles_path)):
            dst = out / src.name
            tmp = dst.with_name(dst.name + ".tmp")
            shutil.copyfile(src, tmp)
            os.replace(tmp, dst)
            paths[key] = dst
        notice = self.urdf_path.parent / "NOTICE"
        if notice.exists() and notice.resolve() != (out / "NOTICE").resolve():
            shutil.copyfile(notice, out / "NOTICE")
        return paths


def load_skier(urdf: str | os.PathLike[str] | None = None,
               muscles: str | os.PathLike[str] | None = None) -> SkierModel:
    """Load the shipped skier, or another athlete's URDF + muscle file.

    With only ``urdf`` given, the muscle file is ``<stem>.muscles.json`` beside it; a
    directory may be given as ``urdf`` (it must hold one ``*.urdf`` file).
    """
    if urdf is None:
        d = default_model_dir()
        urdf, muscles = d / "skier.urdf", (muscles or d / "skier.muscles.json")
    urdf = Path(urdf)
    if urdf.is_dir():
        found = sorted(urdf.glob("*.urdf"))
        if len(found) != 1:
            raise ModelFileError(urdf, f"expected one .urdf file in the folder, found {len(found)}")
        urdf = found[0]
    if muscles is None:
        muscles = urdf.with_name(urdf.stem + ".muscles.json")
    for p in (urdf, Path(muscles)):
        if not Path(p).is_file():
            raise ModelFileError(p, "file not found")
    return SkierModel(urdf, muscles)
