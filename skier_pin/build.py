"""Build the skier model (URDF + muscle file) from the MyoSuite reference models.

The builder reads MyoSuite's MuJoCo models through the ``mujoco`` package (compiled
frames, inertias, sites, wrapping geoms, tendon paths, joint couplings and muscle
parameters) and writes three files that are the project's own model:

``skier.urdf``
    The rigid bodies and joints. Every URDF link frame coincides exactly with the
    corresponding MuJoCo body frame, so path points keep their local coordinates.
    A MuJoCo body with several joints becomes a chain of massless intermediate links
    (``<body>__<joint>``), one URDF joint each.
``skier.muscles.json``
    The muscle elements (paths, wrapping surfaces, Hill parameters, groups), the
    coordinate couplings, the independent coordinates and their ranges.
``NOTICE``
    The sources and their licenses.

Assembly (see ``docs`` in the README for the reasoning):

* MyoBody (legs with patellae, sacrum, five lumbar vertebrae, abdomen, torso, neck,
  head) provides the root: the MuJoCo body ``Full Body`` becomes the URDF root link
  ``root`` on which Pinocchio mounts its free-flyer.
* MyoArm is attached to MyoBody's ``torso`` with the transform MyoSuite itself uses
  for the same purpose in ``torso/assets/myotorso_arm_chain.xml``: a frame at
  ``pos = (0, 0.36, 0.04)`` [m], ``euler = (-1.57, 0, 1.57)`` [rad] (intrinsic xyz) in
  the torso frame plays the role of MyoArm's ``full_body``; the arm's ``thorax`` and
  ``clavicle`` keep their placement relative to it. MyoArm's thorax mass (8.1 kg)
  and the 29.6 kg unnamed trunk body under it are dropped: MyoBody's torso already
  carries the trunk's mass, and the thorax frame is kept only as a massless carrier
  of the shoulder muscles' sites and wrapping surfaces.
* The left arm is the right one mirrored through the torso's sagittal plane
  (S = diag(1, 1, -1) in the torso frame): every local position p -> S p, every local
  rotation R -> S R S, every hinge axis a -> -S a (so equal joint angles give mirrored
  motion and equal muscle lengths), inertia I -> S I S. Names get ``_l`` where the right
  side has ``_r`` (``sternoclavicular_r2`` -> ``sternoclavicular_l2``), otherwise
  ``_r`` / ``_l`` is appended (``humerus`` -> ``humerus_r``).
* Fingers and thumb are locked in a grip posture (:data:`GRIP_POSTURE`); their joints
  become fixed transforms. Wrist, forearm, elbow and shoulder keep their joints.
* One rigid pole per hand: a fixed grip transform in the palm, one hinge
  ``pole_angle_r`` / ``pole_angle_l`` about the palm normal, the pole link ``pole_r``
  and the tip frame ``pole_tip_r``.
* Abdomen translations ``Abs_t1`` / ``Abs_t2`` are locked at 0 in MyoBody (equality
  without a driver) and become fixed joints here.

Muscle parameters: MuJoCo's muscle has gainprm = [range0, range1, force, scale, lmin,
lmax, vmax, fpmax, fvmax] and lengthrange [lr0, lr1]; its normalised length is
range0 + (L - lr0)/L0 with L0 = (lr1 - lr0)/(range1 - range0), a rigid-tendon model.
We take F_max = force, L_opt = L0, L_slack = lr0 - range0 L0, v_max = vmax. For many
MyoTorso elements (and a few arm elements) this gives L_slack < 0, L0 longer than the
whole element, or a fibre outside MuJoCo's own active range at the standing reference
posture (their lengthranges are not physiological); for those the fibre is taken as
optimal at the reference posture and L_mt(ref) is split with the median fibre fraction
of the well-posed elements of the same source model (:func:`_fix_parameters`). The
element's ``parameter_source`` says which rule was used. v_max is 10 L_opt/s for every
element (:data:`DEFAULT_V_MAX`). MuJoCo's muscle has no pennation: the pennation angle
at optimal length is 0 for every element (a documented deviation from the seed's model;
the Hill model in :mod:`skier_pin.muscles` supports it).
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ReferenceDataError
from .io import write_atomic

FORMAT = "skier-pin-muscles/1"

#: Joint values [rad] of the locked finger and thumb joints: a power grip around a pole
#: handle (MCP ~70 deg, PIP ~80 deg, DIP ~45 deg; thumb opposed and flexed).
GRIP_POSTURE: dict[str, float] = {
    "cmc_abduction": 0.40,
    "cmc_flexion": 0.40,
    "mp_flexion": 0.30,
    "ip_flexion": 0.20,
    **{f"mcp{i}_flexion": 1.20 for i in range(2, 6)},
    **{f"mcp{i}_abduction": 0.0 for i in range(2, 6)},
    **{f"pm{i}_flexion": 1.40 for i in range(2, 6)},
    **{f"md{i}_flexion": 0.80 for i in range(2, 6)},
}

#: Where MyoSuite attaches MyoArm on MyoBody's torso (torso/assets/myotorso_arm_chain.xml).
ARM_MOUNT_POS = (0.0, 0.36, 0.04)
ARM_MOUNT_EULER = (-1.57, 0.0, 1.57)

#: MyoBody joints locked by an equality without driver (value 0).
LOCKED_BODY_JOINTS = ("Abs_t1", "Abs_t2")

#: Non-muscle tendons of MyoArm (glenohumeral ligaments): not muscle elements.
ARM_LIGAMENTS = ("s_glenohum_ligament", "m_glenohum_ligament", "i_glenohum_ligament",
                 "coracohum_ligament")

#: Lower-body segments: an element with a path point on one of these lies (at least
#: partly) distal of the hip joint -- the seed's definition of a lower-body muscle.
LOWER_BODY_SEGMENTS = ("femur", "tibia", "patella", "talus", "calcn", "toes")

MIRROR = np.diag([1.0, 1.0, -1.0])

#: Maximum contraction velocity [L_opt/s] for every element (De Groote et al. 2016).
#: MuJoCo's gainprm[6] (vmax, 1.5 or 10 in MyoSuite) belongs to MuJoCo's own
#: force-velocity curve and is not transferred; it is kept under "mujoco".
DEFAULT_V_MAX = 10.0


# ----------------------------------------------------------------------------- data


@dataclass
class JointSpec:
    """One joint of a body, expressed in the body frame (MuJoCo convention).

    ``kind`` is ``revolute``, ``prismatic`` or ``locked`` (a fixed rotation by
    ``value`` about ``axis``, kept so that the transform is exact).
    """

    name: str
    kind: str
    axis: np.ndarray
    anchor: np.ndarray
    lower: float
    upper: float
    value: float = 0.0


@dataclass
class BodySpec:
    """A rigid body: placement in its parent, inertia and joints (all in body frame)."""

    name: str
    parent: str | None
    pos: np.ndarray
    rot: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    joints: list[JointSpec] = field(default_factory=list)
    source: str = ""


@dataclass
class SkierSpec:
    """Everything the builder knows before it writes files."""

    bodies: list[BodySpec]
    muscles: list[dict[str, Any]]
    couplings: list[dict[str, Any]]
    frames: dict[str, dict[str, Any]]
    metadata: dict[str, Any]
    contacts: list[dict[str, Any]] = field(default_factory=list)


# ----------------------------------------------------------------------------- helpers


def find_reference(path: str | os.PathLike[str] | None = None) -> Path:
    """Locate MyoSuite's ``myo_sim`` folder.

    Order: the argument, ``$SKIER_PIN_REFERENCE``, then ``shared/reference/myo_sim``
    in this checkout's parent folders.
    """
    candidates: list[Path] = []
    if path is not None:
        candidates.append(Path(path))
    if os.environ.get("SKIER_PIN_REFERENCE"):
        candidates.append(Path(os.environ["SKIER_PIN_REFERENCE"]))
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidates.append(parent / "shared" / "reference" / "myo_sim")
        candidates.append(parent.parent / "shared" / "reference" / "myo_sim")
    for c in candidates:
        if (c / "body" / "myobody.xml").is_file() and (c / "arm" / "myoarm.xml").is_file():
            return c
    tried = ", ".join(str(c) for c in candidates[:4])
    raise ReferenceDataError(
        "MyoSuite reference models not found (looked for body/myobody.xml and "
        f"arm/myoarm.xml in: {tried}, ...); set SKIER_PIN_REFERENCE to the myo_sim folder"
    )


def _mujoco():
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ReferenceDataError(
            "the model builder needs the 'mujoco' package: pip install 'skier-pin[ref]'"
        ) from exc
    return mujoco


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a MuJoCo quaternion (w, x, y, z), normalised first."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def mat_to_quat(r: np.ndarray) -> list[float]:
    """MuJoCo quaternion (w, x, y, z) of a rotation matrix (w >= 0)."""
    mujoco = _mujoco()
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r, float).ravel())
    if q[0] < 0:
        q = -q
    return q.tolist()


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about a unit axis by ``angle`` [rad] (Rodrigues)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def euler_xyz(angles: tuple[float, float, float]) -> np.ndarray:
    """MuJoCo's default ``euler`` (intrinsic x-y-z, radians) as a rotation matrix."""
    return axis_angle([1, 0, 0], angles[0]) @ axis_angle([0, 1, 0], angles[1]) @ axis_angle(
        [0, 0, 1], angles[2]
    )


def side_name(name: str, side: str) -> str:
    """Give a right-arm name its side: ``_r2`` -> ``_l2`` for the left; else append."""
    m = re.search(r"_r(\d*)$", name)
    if m:
        return name[: m.start()] + f"_{side}{m.group(1)}"
    return f"{name}_{side}"


_GROUP_RULES: list[tuple[str, str]] = [
    # MyoTorso (Christophy lumbar model) fascicle families
    (r"^Ps_", "psoas_major_lumbar"),
    (r"^IL_", "iliocostalis"),
    (r"^LTpT_", "longissimus_thoracis_pars_thoracis"),
    (r"^LTpL_", "longissimus_thoracis_pars_lumborum"),
    (r"^QL_", "quadratus_lumborum"),
    (r"^MF_", "multifidus"),
    (r"^EO\d", "external_oblique"),
    (r"^IO\d", "internal_oblique"),
    (r"^rect_abd", "rectus_abdominis"),
    # MyoLeg (Rajagopal 2016)
    (r"^addmag", "adductor_magnus"),
    (r"^glmax\d", "gluteus_maximus"),
    (r"^glmed\d", "gluteus_medius"),
    (r"^glmin\d", "gluteus_minimus"),
    # MyoArm (MoBL-ARMS)
    (r"^DELT\d", "deltoid"),
    (r"^PECM\d", "pectoralis_major"),
    (r"^LAT\d", "latissimus_dorsi"),
    (r"^FDS\d", "flexor_digitorum_superficialis"),
    (r"^FDP\d", "flexor_digitorum_profundus"),
    (r"^EDC\d", "extensor_digitorum"),
    (r"^RI\d", "radial_interossei"),
    (r"^UI_UB\d", "ulnar_interossei"),
    (r"^LU_RB\d", "lumbricals"),
]

_ARM_GROUPS = {
    "SUPSP": "supraspinatus", "INFSP": "infraspinatus", "SUBSC": "subscapularis",
    "TMIN": "teres_minor", "TMAJ": "teres_major", "CORB": "coracobrachialis",
    "TRIlong": "triceps_long", "TRIlat": "triceps_lateral", "TRImed": "triceps_medial",
    "ANC": "anconeus", "SUP": "supinator", "BIClong": "biceps_long",
    "BICshort": "biceps_short", "BRA": "brachialis", "BRD": "brachioradialis",
    "ECRL": "extensor_carpi_radialis_longus", "ECRB": "extensor_carpi_radialis_brevis",
    "ECU": "extensor_carpi_ulnaris", "FCR": "flexor_carpi_radialis",
    "FCU": "flexor_carpi_ulnaris", "PL": "palmaris_longus", "PT": "pronator_teres",
    "PQ": "pronator_quadratus", "EDM": "extensor_digiti_minimi", "EIP": "extensor_indicis",
    "EPL": "extensor_pollicis_longus", "EPB": "extensor_pollicis_brevis",
    "FPL": "flexor_pollicis_longus", "APL": "abductor_pollicis_longus",
    "OP": "opponens_pollicis",
}


def muscle_group(source_name: str) -> str:
    """Anatomical muscle of an element (without side), for decomposition weights.

    Numbered or fascicle-labelled parts of one named muscle (``glmax1..3``,
    ``DELT1..3``, the lumbar fascicles ``MF_m1s`` ...) form one group; separately named
    heads (``TRIlong``, ``TRIlat``, ``TRImed``) are their own groups.
    """
    base = re.sub(r"_[rl]$", "", source_name)
    for pattern, group in _GROUP_RULES:
        if re.search(pattern, base):
            return group
    return _ARM_GROUPS.get(base, base)


# ----------------------------------------------------------------------------- extraction


class _Source:
    """A compiled MuJoCo model with name look-ups."""

    def __init__(self, path: Path) -> None:
        mujoco = _mujoco()
        self.mujoco = mujoco
        self.path = path
        try:
            self.m = mujoco.MjModel.from_xml_path(str(path))
        except Exception as exc:  # mujoco raises ValueError with its own message
            raise ReferenceDataError(f"{path}: MuJoCo could not load the model: {exc}") from exc

    def name(self, objtype: Any, i: int) -> str:
        return self.mujoco.mj_id2name(self.m, objtype, i) or ""

    def body_name(self, i: int) -> str:
        return self.name(self.mujoco.mjtObj.mjOBJ_BODY, i)

    def body_spec(self, b: int, name: str, parent: str | None, source: str) -> BodySpec:
        m = self.m
        rot_i = quat_to_mat(m.body_iquat[b])
        inertia = rot_i @ np.diag(m.body_inertia[b]) @ rot_i.T
        joints = []
        for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
            jtype = int(m.jnt_type[j])
            if jtype == self.mujoco.mjtJoint.mjJNT_FREE:
                continue
            kind = {int(self.mujoco.mjtJoint.mjJNT_HINGE): "revolute",
                    int(self.mujoco.mjtJoint.mjJNT_SLIDE): "prismatic"}.get(jtype)
            if kind is None:
                raise ReferenceDataError(
                    f"{self.path}: joint {self.name(self.mujoco.mjtObj.mjOBJ_JOINT, j)!r} "
                    f"has type {jtype}; only hinge and slide joints are supported"
                )
            joints.append(
                JointSpec(
                    name=self.name(self.mujoco.mjtObj.mjOBJ_JOINT, j),
                    kind=kind,
                    axis=m.jnt_axis[j].copy(),
                    anchor=m.jnt_pos[j].copy(),
                    lower=float(m.jnt_range[j, 0]),
                    upper=float(m.jnt_range[j, 1]),
                )
            )
        return BodySpec(
            name=name,
            parent=parent,
            pos=m.body_pos[b].copy(),
            rot=quat_to_mat(m.body_quat[b]),
            mass=float(m.body_mass[b]),
            com=m.body_ipos[b].copy(),
            inertia=inertia,
            joints=joints,
            source=source,
        )

    def couplings(self, rename) -> list[dict[str, Any]]:
        m, mj = self.m, self.mujoco
        out = []
        for e in range(m.neq):
            if m.eq_type[e] != mj.mjtEq.mjEQ_JOINT:
                raise ReferenceDataError(
                    f"{self.path}: equality {self.name(mj.mjtObj.mjOBJ_EQUALITY, e)!r} is not "
                    "a joint coupling; only joint equalities are supported"
                )
            dep = self.name(mj.mjtObj.mjOBJ_JOINT, m.eq_obj1id[e])
            drv = (self.name(mj.mjtObj.mjOBJ_JOINT, m.eq_obj2id[e])
                   if m.eq_obj2id[e] >= 0 else None)
            out.append({
                "joint": rename(dep),
                "driver": rename(drv) if drv else None,
                "polycoef": [float(c) for c in m.eq_data[e, :5]],
            })
        return out

    def muscles(self, body_rename, site_rename, muscle_rename, skip=(),
                mirror=False, source="") -> list[dict[str, Any]]:
        m, mj = self.m, self.mujoco
        s = MIRROR if mirror else np.eye(3)
        elements = []
        g = m.actuator_gainprm
        lr = m.actuator_lengthrange
        for a in range(m.nu):
            if m.actuator_trntype[a] != mj.mjtTrn.mjTRN_TENDON:
                raise ReferenceDataError(f"{self.path}: actuator {a} is not tendon-driven")
            t = int(m.actuator_trnid[a, 0])
            tname = self.name(mj.mjtObj.mjOBJ_TENDON, t)
            if tname in skip:
                continue
            aname = self.name(mj.mjtObj.mjOBJ_ACTUATOR, a)
            path = []
            for w in range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t]):
                wt, oid = int(m.wrap_type[w]), int(m.wrap_objid[w])
                if wt == mj.mjtWrap.mjWRAP_SITE:
                    path.append({
                        "type": "site",
                        "name": site_rename(self.name(mj.mjtObj.mjOBJ_SITE, oid)),
                        "body": body_rename(self.body_name(m.site_bodyid[oid])),
                        "pos": (s @ m.site_pos[oid]).tolist(),
                    })
                elif wt in (mj.mjtWrap.mjWRAP_SPHERE, mj.mjtWrap.mjWRAP_CYLINDER):
                    side = int(round(m.wrap_prm[w]))
                    rot = quat_to_mat(m.geom_quat[oid])
                    path.append({
                        "type": "wrap",
                        "shape": "sphere" if wt == mj.mjtWrap.mjWRAP_SPHERE else "cylinder",
                        "name": site_rename(self.name(mj.mjtObj.mjOBJ_GEOM, oid)),
                        "body": body_rename(self.body_name(m.geom_bodyid[oid])),
                        "pos": (s @ m.geom_pos[oid]).tolist(),
                        "quat": mat_to_quat(s @ rot @ s),
                        "radius": float(m.geom_size[oid, 0]),
                        "side_site": None if side < 0 else {
                            "name": site_rename(self.name(mj.mjtObj.mjOBJ_SITE, side)),
                            "body": body_rename(self.body_name(m.site_bodyid[side])),
                            "pos": (s @ m.site_pos[side]).tolist(),
                        },
                    })
                else:
                    raise ReferenceDataError(
                        f"{self.path}: tendon {tname!r} uses wrap type {wt}; only sites, "
                        "spheres and cylinders are supported"
                    )
            l0 = (lr[a, 1] - lr[a, 0]) / (g[a, 1] - g[a, 0])
            elements.append({
                "name": muscle_rename(aname),
                "source_name": aname,
                "group": muscle_group(aname),
                "side": "r" if muscle_rename(aname).endswith("_r") else (
                    "l" if muscle_rename(aname).endswith("_l") else ""),
                "source": source,
                "path": path,
                "F_max": float(g[a, 2]),
                "L_opt": float(l0),
                "L_slack": float(lr[a, 0] - g[a, 0] * l0),
                "L_star": float(lr[a, 0] + (1.0 - g[a, 0]) * l0),
                "pennation": 0.0,
                "v_max": DEFAULT_V_MAX,
                "mujoco": {
                    "gainprm": [float(x) for x in g[a, :9]],
                    "lengthrange": [float(lr[a, 0]), float(lr[a, 1])],
                },
            })
        return elements


def _fix_parameters(elements: list[dict[str, Any]], mtu_length: dict[str, float]) -> None:
    """Apply the documented fallback for ill-posed MuJoCo Hill parameters (see module doc).

    An element is well posed when L_slack >= 0, L_opt <= 1.5 L_mt(ref) and, at the
    reference posture (MyoSuite's qpos0, standing), its normalised fibre length
    (L_mt - L_slack)/L_opt lies within MuJoCo's active range [lmin, lmax] (gainprm[4:6]):
    MuJoCo's own model can then generate force there. Otherwise the fibre is taken as
    optimal at the reference posture: L_opt + L_slack = L_mt(ref), split with the median
    fibre fraction L_opt / (L_opt + L_slack) of the well-posed elements of the same source.
    """
    def well_posed(e: dict[str, Any]) -> bool:
        lmt = mtu_length[e["name"]]
        lmin, lmax = e["mujoco"]["gainprm"][4:6]
        if not (e["L_slack"] >= 0.0 and 0.0 < e["L_opt"] <= 1.5 * lmt):
            return False
        return lmin <= (lmt - e["L_slack"]) / e["L_opt"] <= lmax

    by_source: dict[str, list[float]] = {}
    for e in elements:
        if well_posed(e):
            by_source.setdefault(e["source"], []).append(
                e["L_opt"] / (e["L_opt"] + e["L_slack"]))
    for e in elements:
        e.pop("L_star")
        if well_posed(e):
            e["parameter_source"] = "mujoco: L_opt = L0, L_slack = lr0 - range0*L0"
            continue
        frac = float(np.median(by_source[e["source"]]))
        lmt = mtu_length[e["name"]]
        e["L_opt"] = frac * lmt
        e["L_slack"] = (1.0 - frac) * lmt
        e["parameter_source"] = (
            f"fallback: optimal fibre at the reference posture, L_opt + L_slack = L_mt(ref) "
            f"split with median fibre fraction {frac:.4f} of {e['source']}"
        )


# ----------------------------------------------------------------------------- assembly


@dataclass(frozen=True)
class BuildOptions:
    """Options of the skier build.

    Attributes:
        pole_length_ratio: pole length / standing height (seed: 0.83).
        pole_mass: [kg].
        pole_grip_offset: distance from the pole's top to the grip point [m].
        pole_radius: shaft radius for the pole's axial inertia [m].
    """

    pole_length_ratio: float = 0.83
    pole_mass: float = 0.2
    pole_grip_offset: float = 0.05
    pole_radius: float = 0.009


def _tree_order(src: _Source, root: int) -> list[int]:
    m = src.m
    order, stack = [], [root]
    while stack:
        b = stack.pop()
        order.append(b)
        kids = [c for c in range(1, m.nbody) if m.body_parentid[c] == b and c != b]
        stack.extend(reversed(kids))
    return order


def _standing_height(src: _Source) -> tuple[float, float]:
    """Standing height [m] and foot-bottom z of MyoBody at qpos0 from its mesh geoms."""
    mj, m = src.mujoco, src.m
    d = mj.MjData(m)
    mj.mj_forward(m, d)
    zs = []
    for gi in range(m.ngeom):
        if m.geom_type[gi] != mj.mjtGeom.mjGEOM_MESH or m.geom_bodyid[gi] == 0:
            continue
        c, h = m.geom_aabb[gi, :3], m.geom_aabb[gi, 3:]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = d.geom_xpos[gi] + (d.geom_xmat[gi].reshape(3, 3) @ (c + corners * h).T).T
        zs.append(pts[:, 2])
    z = np.concatenate(zs)
    return float(z.max() - z.min()), float(z.min())


def assemble(reference: str | os.PathLike[str] | None = None,
             options: BuildOptions | None = None) -> SkierSpec:
    """Read the reference models and assemble the skier (nothing is written)."""
    options = options or BuildOptions()
    ref = find_reference(reference)
    body_src = _Source(ref / "body" / "myobody.xml")
    arm_src = _Source(ref / "arm" / "myoarm.xml")
    mj = body_src.mujoco

    bodies: list[BodySpec] = []
    # --- MyoBody
    mb = body_src.m
    root_id = mj.mj_name2id(mb, mj.mjtObj.mjOBJ_BODY, "Full Body")
    body_rename = {"Full Body": "root"}

    def bname(n: str) -> str:
        return body_rename.get(n, n)

    for b in _tree_order(body_src, root_id):
        name = body_src.body_name(b)
        parent = None if b == root_id else bname(body_src.body_name(mb.body_parentid[b]))
        spec = body_src.body_spec(b, bname(name), parent, "MyoBody")
        if b == root_id:
            spec.pos, spec.rot = np.zeros(3), np.eye(3)
        for j in spec.joints:
            if j.name in LOCKED_BODY_JOINTS:
                j.kind, j.value = "locked", 0.0
        bodies.append(spec)
    height, foot_z = _standing_height(body_src)

    # --- MyoArm, right then mirrored left
    ma = arm_src.m
    full = mj.mj_name2id(ma, mj.mjtObj.mjOBJ_BODY, "full_body")
    thorax = mj.mj_name2id(ma, mj.mjtObj.mjOBJ_BODY, "thorax")
    dropped = {b for b in range(ma.nbody) if ma.body_parentid[b] == thorax and b != thorax}
    arm_order = [b for b in _tree_order(arm_src, full) if b not in dropped and b != full]
    mount_rot = euler_xyz(ARM_MOUNT_EULER)
    grip_joints: dict[str, float] = {}

    def arm_bodies(side: str) -> list[BodySpec]:
        s = MIRROR if side == "l" else np.eye(3)
        out = [BodySpec(
            name=f"arm_mount_{side}", parent="torso",
            pos=s @ np.array(ARM_MOUNT_POS), rot=s @ mount_rot @ s, mass=0.0,
            com=np.zeros(3), inertia=np.zeros((3, 3)), source="MyoArm (MyoSuite mount)")]
        for b in arm_order:
            name = arm_src.body_name(b)
            pid = ma.body_parentid[b]
            parent = f"arm_mount_{side}" if pid == full else side_name(arm_src.body_name(pid), side)
            spec = arm_src.body_spec(b, side_name(name, side), parent, "MyoArm")
            if b == thorax:
                spec.mass, spec.com, spec.inertia = 0.0, np.zeros(3), np.zeros((3, 3))
            for j in spec.joints:
                if j.name in GRIP_POSTURE:
                    j.kind, j.value = "locked", GRIP_POSTURE[j.name]
                    grip_joints[side_name(j.name, side)] = GRIP_POSTURE[j.name]
                j.name = side_name(j.name, side)
                j.axis = -s @ j.axis if side == "l" else j.axis
                j.anchor = s @ j.anchor
            spec.pos, spec.rot = s @ spec.pos, s @ spec.rot @ s
            spec.com, spec.inertia = s @ spec.com, s @ spec.inertia @ s
            out.append(spec)
        return out

    right = arm_bodies("r")
    bodies += right
    pole_r = _pole_bodies("r", right, options, height)
    bodies += pole_r
    left = arm_bodies("l")
    bodies += left
    bodies += _mirror_pole(pole_r)

    # --- couplings
    couplings = [c for c in body_src.couplings(lambda n: n) if c["joint"] not in LOCKED_BODY_JOINTS]
    for side in ("r", "l"):
        couplings += arm_src.couplings(lambda n, side=side: side_name(n, side))

    # --- muscles
    muscles = body_src.muscles(bname, lambda n: n, lambda n: n, source="MyoBody")
    for side in ("r", "l"):
        muscles += arm_src.muscles(
            lambda n, side=side: side_name(n, side),
            lambda n, side=side: side_name(n, side),
            lambda n, side=side: side_name(n, side),
            skip=ARM_LIGAMENTS, mirror=(side == "l"), source="MyoArm",
        )
    mtu = _reference_lengths(body_src, arm_src, muscles)
    _fix_parameters(muscles, mtu)
    for e in muscles:
        bodies_on_path = {p["body"] for p in e["path"]}
        e["lower_body"] = any(
            re.sub(r"_[rl]$", "", b) in LOWER_BODY_SEGMENTS for b in bodies_on_path)

    frames = {
        f"pole_tip_{s}": {"body": f"pole_tip_{s}"} for s in ("r", "l")
    }
    contacts = _foot_contacts(body_src, foot_z)
    metadata = {
        "standing_height_m": height,
        "foot_bottom_z_at_reference_m": foot_z,
        "pole_length_m": options.pole_length_ratio * height,
        "pole_mass_kg": options.pole_mass,
        "pole_grip_offset_m": options.pole_grip_offset,
        "grip_posture_rad": grip_joints,
        "arm_mount": {"pos": list(ARM_MOUNT_POS), "euler_xyz": list(ARM_MOUNT_EULER),
                      "parent": "torso", "source": "torso/assets/myotorso_arm_chain.xml"},
        "root_reference_pos": [float(x) for x in mb.body_pos[root_id]],
    }
    return SkierSpec(bodies, muscles, couplings, frames, metadata, contacts)


#: Half the distance between the medial and lateral contact points of heel and forefoot [m].
CONTACT_HALF_WIDTH = {"heel": 0.02, "forefoot": 0.035}


def _foot_contacts(src: _Source, foot_z: float) -> list[dict[str, Any]]:
    """Heel and forefoot contact points of each foot, on the calcaneus body.

    At MyoBody's reference posture (feet flat), the heel points lie under the
    calcaneus origin and the forefoot points under the MTP joint (the toes' origin),
    both on the sole (the lowest mesh point, ``foot_z``), each as a medial/lateral
    pair (:data:`CONTACT_HALF_WIDTH`) so that a foot has a support polygon.
    """
    mj, m = src.mujoco, src.m
    d = mj.MjData(m)
    mj.mj_forward(m, d)
    out = []
    for side in ("r", "l"):
        calcn = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, f"calcn_{side}")
        toes = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, f"toes_{side}")
        r, p = d.xmat[calcn].reshape(3, 3), d.xpos[calcn]
        fwd = d.xpos[toes] - p
        fwd[2] = 0.0
        fwd /= np.linalg.norm(fwd)
        lateral = np.cross(fwd, [0.0, 0.0, 1.0]) * (1.0 if side == "r" else -1.0)
        for where, anchor in (("heel", p), ("forefoot", d.xpos[toes])):
            for edge, sign in (("medial", -1.0), ("lateral", 1.0)):
                w = anchor + sign * CONTACT_HALF_WIDTH[where] * lateral
                w = np.array([w[0], w[1], foot_z])
                out.append({
                    "name": f"{where}_{edge}_{side}",
                    "body": f"calcn_{side}",
                    "pos": (r.T @ (w - p)).tolist(),
                    "kind": where,
                })
    return out


def _reference_lengths(body_src: _Source, arm_src: _Source, muscles) -> dict[str, float]:
    """Musculotendon lengths at qpos0 from MuJoCo (used by the parameter fallback)."""
    mj = body_src.mujoco
    out: dict[str, float] = {}
    for src, rename in ((body_src, [lambda n: n]),
                        (arm_src, [lambda n: side_name(n, "r"), lambda n: side_name(n, "l")])):
        d = mj.MjData(src.m)
        mj.mj_forward(src.m, d)
        for a in range(src.m.nu):
            t = src.m.actuator_trnid[a, 0]
            for rn in rename:
                out[rn(src.name(mj.mjtObj.mjOBJ_ACTUATOR, a))] = float(d.ten_length[t])
    return out


def _chain_transform(bodies: dict[str, BodySpec], name: str,
                     stop: str) -> tuple[np.ndarray, np.ndarray]:
    """Placement (R, p) of body ``name`` in body ``stop`` with locked joints applied."""
    r, p = np.eye(3), np.zeros(3)
    b = bodies[name]
    while b.name != stop:
        rb, pb = b.rot, b.pos
        for j in b.joints:
            if j.kind == "locked":
                rj = axis_angle(j.axis, j.value)
                pb = pb + rb @ (j.anchor - rj @ j.anchor)
                rb = rb @ rj
            elif j.kind != "locked" and b.name != name:
                raise ReferenceDataError(f"body {b.name!r} between the hand and the grip moves")
        r, p = rb @ r, rb @ p + pb
        b = bodies[b.parent]
    return r, p


def _pole_bodies(side: str, arm: list[BodySpec], options: BuildOptions,
                 height: float) -> list[BodySpec]:
    """The pole held in the right hand: grip frame, hinge, pole and tip.

    The hand frame is ``capitate`` (rigidly connected to the metacarpals once the
    fingers are locked). The grip point is 60 % of the way from the capitate to the
    third MCP joint, 2 cm palmar. The hinge axis is the palm normal (palmar); at
    ``pole_angle = 0`` the pole points along the knuckle line from the index to the
    little finger (out of the ulnar side of the fist), and positive angles turn it
    about the palmar normal (right-hand rule).
    """
    bodies = {b.name: b for b in arm}
    hand = side_name("capitate", side)

    def origin(body: str) -> np.ndarray:
        return _chain_transform(bodies, side_name(body, side), hand)[1]

    mcp2, mcp3, mcp5 = origin("proxph2"), origin("proxph3"), origin("proxph5")
    proxph3 = bodies[side_name("proxph3", side)]
    flex_axis = next(j.axis for j in proxph3.joints if j.name.startswith("mcp3_flexion"))
    # axis of MCP3 flexion in the hand frame, before the (locked) finger rotations
    r_mc3 = _chain_transform(bodies, proxph3.parent, hand)[0]
    # a flexing finger moves its tip along axis x (metacarpal direction): the palmar side
    palmar = np.cross(r_mc3 @ proxph3.rot @ flex_axis, mcp3 / np.linalg.norm(mcp3))
    palmar /= np.linalg.norm(palmar)
    knuckle = mcp5 - mcp2
    knuckle -= palmar * (palmar @ knuckle)
    knuckle /= np.linalg.norm(knuckle)
    e2 = np.cross(palmar, knuckle)
    grip = 0.6 * mcp3 + 0.02 * palmar
    rot = np.column_stack([knuckle, e2, palmar])  # pole frame: x along the pole
    length = options.pole_length_ratio * height
    tip = length - options.pole_grip_offset
    com = length / 2.0 - options.pole_grip_offset
    m = options.pole_mass
    i_perp = m * length**2 / 12.0
    i_ax = 0.5 * m * options.pole_radius**2
    return [
        BodySpec(
            name=f"pole_{side}", parent=hand, pos=grip, rot=rot, mass=m,
            com=np.array([com, 0.0, 0.0]), inertia=np.diag([i_ax, i_perp, i_perp]),
            joints=[JointSpec(f"pole_angle_{side}", "revolute", np.array([0.0, 0.0, 1.0]),
                              np.zeros(3), -math.pi, math.pi)],
            source="skier-pin pole",
        ),
        BodySpec(name=f"pole_tip_{side}", parent=f"pole_{side}", pos=np.array([tip, 0, 0]),
                 rot=np.eye(3), mass=0.0, com=np.zeros(3), inertia=np.zeros((3, 3)),
                 source="skier-pin pole"),
    ]


def _mirror_pole(pole_r: list[BodySpec]) -> list[BodySpec]:
    out = []
    for b in pole_r:
        joints = [JointSpec(side_name(j.name, "l"), j.kind, -MIRROR @ j.axis,
                            MIRROR @ j.anchor, j.lower, j.upper, j.value) for j in b.joints]
        out.append(BodySpec(
            name=side_name(b.name, "l"), parent=side_name(b.parent, "l"),
            pos=MIRROR @ b.pos, rot=MIRROR @ b.rot @ MIRROR, mass=b.mass,
            com=MIRROR @ b.com, inertia=MIRROR @ b.inertia @ MIRROR, joints=joints,
            source=b.source))
    return out


# ----------------------------------------------------------------------------- writing


def _f(x: float) -> str:
    """Shortest round-trip decimal of a float (deterministic, exact)."""
    x = float(x)
    return "0" if x == 0.0 else repr(x)


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def _rpy(r: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return np.asarray(pin.rpy.matrixToRpy(np.asarray(r, float)))


def _origin(r: np.ndarray, p: np.ndarray) -> str:
    return f'<origin xyz="{_vec(p)}" rpy="{_vec(_rpy(r))}"/>'


def urdf_text(spec: SkierSpec) -> str:
    """The URDF of an assembled skier (deterministic text)."""
    lines = ['<?xml version="1.0"?>',
             '<!-- Generated by skier_pin.build from MyoSuite models; see NOTICE. -->',
             '<robot name="skier">']

    def link(name: str, b: BodySpec | None) -> None:
        if b is None or b.mass <= 0.0:
            lines.append(f'  <link name="{name}"/>')
            return
        i = b.inertia
        lines.extend([
            f'  <link name="{name}">',
            "    <inertial>",
            f'      <origin xyz="{_vec(b.com)}" rpy="0 0 0"/>',
            f'      <mass value="{_f(b.mass)}"/>',
            f'      <inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}" '
            f'iyy="{_f(i[1, 1])}" iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/>',
            "    </inertial>",
            "  </link>",
        ])

    def joint(name: str, kind: str, parent: str, child: str, r, p, axis=None,
              lower=0.0, upper=0.0) -> None:
        lines.append(f'  <joint name="{name}" type="{kind}">')
        lines.append(f"    {_origin(r, p)}")
        lines.append(f'    <parent link="{parent}"/>')
        lines.append(f'    <child link="{child}"/>')
        if kind != "fixed":
            lines.append(f'    <axis xyz="{_vec(axis)}"/>')
            lines.append(f'    <limit lower="{_f(lower)}" upper="{_f(upper)}" effort="1e4" '
                         'velocity="100"/>')
        lines.append("  </joint>")

    for b in spec.bodies:
        if b.parent is None:
            link(b.name, b)
            continue
        # accumulated transform from the previous URDF frame to the next joint / the body
        r_acc, p_acc = b.rot.copy(), b.pos.copy()
        prev = b.parent
        movable = [k for k, j in enumerate(b.joints) if j.kind != "locked"]
        # the last movable joint may end directly in the body's link when nothing follows
        direct = (bool(movable) and movable[-1] == len(b.joints) - 1
                  and not np.any(b.joints[-1].anchor))
        for k, j in enumerate(b.joints):
            if j.kind == "locked":
                rj = axis_angle(j.axis, j.value)
                p_acc = p_acc + r_acc @ (j.anchor - rj @ j.anchor)
                r_acc = r_acc @ rj
                continue
            last = direct and k == movable[-1]
            child = b.name if last else f"{b.name}__{j.name}"
            if not last:
                link(child, None)
            joint(j.name, j.kind, prev, child, r_acc, p_acc + r_acc @ j.anchor, j.axis,
                  j.lower, j.upper)
            prev = child
            r_acc, p_acc = np.eye(3), -j.anchor.copy()
            if last:
                break
        else:
            joint(f"{b.name}__fixed", "fixed", prev, b.name, r_acc, p_acc)
        link(b.name, b)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def muscle_document(spec: SkierSpec) -> dict[str, Any]:
    """The JSON document of muscles, couplings and coordinates."""
    coords = []
    dependent = {c["joint"] for c in spec.couplings}
    for b in spec.bodies:
        for j in b.joints:
            if j.kind != "locked" and j.name not in dependent:
                coords.append({"name": j.name, "type": j.kind, "lower": j.lower, "upper": j.upper})
    return {
        "format": FORMAT,
        "description": "Muscle elements, couplings and coordinates of the skier-pin skier. "
                       "Positions [m] are in the named body's frame (= URDF link frame); "
                       "quaternions are (w, x, y, z); forces [N]; lengths [m]; v_max [L_opt/s].",
        "generator": "skier_pin.build",
        "muscle_model_defaults": {"curves": "DeGroote2016", "tendon_strain_at_F_max": 0.049},
        "metadata": spec.metadata,
        "root": spec.bodies[0].name,
        "coordinates": coords,
        "couplings": spec.couplings,
        "frames": spec.frames,
        "contacts": spec.contacts,
        "muscles": spec.muscles,
    }


NOTICE_TEXT = """skier-pin generated model (urdf/skier.urdf, urdf/skier.muscles.json)
===============================================================================

These files were generated by skier_pin.build from the MyoSuite musculoskeletal
models (MyoHub/myo_sim, commit 2cef885481677742e4d19adb934b1b7be438cf6a, version
0.1.0), read through the MuJoCo Python package. No MyoSuite file is redistributed;
the generated files contain numbers derived from them (body frames, inertias, site
and wrapping-surface positions, tendon paths, joint couplings, muscle parameters).

MyoSuite / myo_sim: Copyright (c) MyoSuite authors (Vikash Kumar, Vittorio
Caggiano, Huawei Wang, Guillaume Durandau, Huiyi Wang, Rohan Walia, Morgane Billot,
Kevin Garzon-Aguirre, Swathika Subramanian, Mohamed Irfan Refai and others).
Licensed under the Apache License, Version 2.0: http://www.apache.org/licenses/LICENSE-2.0

The MyoSuite models are themselves derived from published OpenSim models:
- MyoLeg: Rajagopal et al. 2016, "Full-body musculoskeletal model for muscle-driven
  simulation of human gait", IEEE TBME 63(10).
- MyoTorso: Christophy et al. 2012, "A musculoskeletal model for the lumbar spine",
  Biomech Model Mechanobiol 11.
- MyoArm: MoBL-ARMS, Saul et al. 2015, "Benchmarking of dynamic simulation
  predictions in two software platforms using an upper limb musculoskeletal model",
  CMBBE 18(13); Holzbaur et al. 2005.

Changes made by skier-pin: MyoArm attached to MyoBody's torso (the mount MyoSuite uses
in myotorso_arm_chain.xml), MyoArm's thorax and trunk masses removed, the arm mirrored
to make a left arm, fingers locked in a grip posture, two poles added, Hill parameters
derived from MuJoCo's muscle parameters with a documented fallback, muscle groups
assigned. The poles and these changes are skier-pin's (Apache-2.0).
"""


def write(spec: SkierSpec, out_dir: str | os.PathLike[str], stem: str = "skier") -> dict[str, Path]:
    """Write ``<stem>.urdf``, ``<stem>.muscles.json`` and ``NOTICE`` atomically."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"urdf": out / f"{stem}.urdf", "muscles": out / f"{stem}.muscles.json",
             "notice": out / "NOTICE"}
    write_atomic(paths["urdf"], urdf_text(spec))
    write_atomic(paths["muscles"], json.dumps(muscle_document(spec), indent=1) + "\n")
    write_atomic(paths["notice"], NOTICE_TEXT)
    return paths


def build(out_dir: str | os.PathLike[str] = "urdf", reference=None,
          options: BuildOptions | None = None) -> dict[str, Path]:
    """Assemble the skier from the reference models and write it to ``out_dir``."""
    return write(assemble(reference, options), out_dir)


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description="Build the skier model from MyoSuite")
    parser.add_argument("--out", default="urdf")
    parser.add_argument("--reference", default=None, help="path of MyoSuite's myo_sim folder")
    args = parser.parse_args(argv)
    paths = build(args.out, args.reference)
    for k, p in paths.items():
        print(f"{k}: {p}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
