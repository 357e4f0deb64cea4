"""Motion: trials (q, v, a, pole forces, foot contacts) from data, as a user has them.

Three inputs, one pipeline (seed ch. 4.3: joint angles, spine curvature and pole position
from a 2D video at 50 Hz, pole forces from load cells at 100 Hz, everything smoothed by a
spline, mapped from a 2D dummy onto the 3D model):

* :func:`load_angles` -- sagittal joint angles from a CSV file with units in the headers
  (the *angles table*, columns below), or an OpenSim ``.mot`` / ``.sto`` file of the
  model's coordinate names;
* :func:`load_markers` -- 2D joint-centre trajectories (digitized video) solved by inverse
  kinematics onto the 3D model;
* :func:`load_pole_forces` -- axial pole forces at their own rate, resampled onto the motion.

Pipeline (the same for every input and for :func:`skier_pin.generate.double_poling`):

1. read the table and convert to SI (rad, m, s);
2. one spline per column: FITPACK quintic spline (``scipy.interpolate.splrep``, k = 5),
   interpolating by default (the seed used a Bezier *interpolation* spline) or smoothing
   when ``smoothing`` is given; with ``periodic=True`` (default) the file holds one cycle
   and the spline is *periodic*, i.e. the cycle's end joins its start with continuous
   values and first to fourth derivatives;
3. the splines are evaluated on a dense grid (the output frames plus intermediate points,
   at least 200 Hz) and each dense sample is mapped to a model configuration (below);
4. the mapped model coordinates (root x, y, z, root pitch, joints) are splined again
   (quintic, interpolating, periodic) and differentiated: v and a are that spline's first
   and second derivatives at the output frames (root twist converted to Pinocchio's
   LOCAL free-flyer convention). q at the output frames is the exact mapping, so the
   contact and pole constraints hold exactly at every output frame.

Angles table (CSV)
------------------
First non-comment line: column names with units in brackets, e.g. ``knee [deg]``.
Lines starting with ``#`` are comments (``# synthetic: ...`` marks generated data).
Angles accept ``[deg]`` or ``[rad]``, lengths ``[m]``, ``[cm]``, ``[mm]``, time ``[s]``,
``[ms]``. Every angle is zero in the model's neutral standing posture.

================== ======== ==============================================================
column             required meaning (model coordinate it drives)
================== ======== ==============================================================
time               yes      [s], strictly increasing
ankle              yes      dorsiflexion + (``ankle_angle``)
knee               yes      flexion + (``knee_angle``; knee translations follow couplings)
hip | hip_trunk    one      ``hip``: thigh vs pelvis, flexion + (``hip_flexion``);
                            ``hip_trunk``: the 2D thigh-vs-trunk angle, flexion +;
                            hip_flexion = hip_trunk - trunk_curvature
shoulder           yes      arm elevation vs the thorax, + forward/up, - behind the trunk
                            (``shoulder_elv``, signed, in the plane ``shoulder_plane``)
shoulder_plane     no       plane of elevation (``elv_angle``), default 90 deg = sagittal
shoulder_rotation  no       humeral rotation (``shoulder_rot``), default 0
elbow              yes      flexion + (``elbow_flexion``)
wrist              no       sagittal hand-vs-forearm angle (``deviation``), + = hand tilted
                            forward (towards the thumb), default 0
toes               no       ``mtp_angle``; default: solved so the toes lie flat (level)
hand_to_pole |     one      ``hand_to_pole``: the hand-to-pole hinge (``pole_angle``);
pole_inclination            ``pole_inclination``: pole axis vs the vertical in the world
                            sagittal plane, + = tip behind the grip; pole_angle is solved
                            in closed form from the hand orientation
trunk_curvature    yes      thorax vs pelvis, flexion + (``flex_extension`` solved through
                            the lumbar couplings that spread it over L1-L5)
pelvis_inclination no       root pitch, forward (anterior) tilt +
trunk_inclination  no       thorax forward rotation from its standing orientation
                            = pelvis_inclination + trunk_curvature (give at most one of the
                            two; without either the pelvis pitch puts the feet flat)
root_x, root_z     no       [m] root (pelvis origin) position; default from the feet
================== ======== ==============================================================

Sided columns (all but trunk_curvature, pelvis/trunk inclination and root_x/z) apply to
both sides; give ``<name>_r`` and ``<name>_l`` instead for different sides.

Mapping to the model (conventions found with Pinocchio forward kinematics)
-------------------------------------------------------------------------
* World: x forward, y left, z up; podium top at z = 0. The root (pelvis) only pitches
  about the world y axis (+ = forward tilt, nose down) and stays at y = 0.
* Knee, hip, ankle: flexion / dorsiflexion positive, as in OpenSim (hip_flexion +0.5 rad
  moves the knee 0.19 m forward; ankle +0.3 lifts the toes). Left coordinates with the
  values of the right ones give the mirror image (verified for every driven coordinate).
* Lumbar: flex_extension > 0 is *extension*; the thorax rotates 1.875 x flex_extension
  relative to the pelvis (L1-L5 couplings), so trunk_curvature = -1.875 flex_extension
  for the shipped model (inverted numerically from forward kinematics, not hard-coded).
  The 2D thigh-vs-trunk angle is exactly hip + trunk_curvature.
* Shoulder: with elv_angle = 90 deg (flexion plane) shoulder_elv is the sagittal angle of
  the humerus vs the thorax within ~1.5 deg; > 0 moves the elbow forward, < 0 behind the
  trunk. MoBL-ARMS' nominal range [0, 180] deg is not enforced; the scapulohumeral
  couplings are linear and extrapolate to negative elevations. Note that the arm's angle
  from the world vertical is shoulder - (pelvis_inclination + trunk_curvature).
* Hand: at pro_sup = 0 the palm faces medially, thumb forward; the wrist's sagittal motion
  is then radial/ulnar deviation (``deviation`` +0.3 rad moves the third metacarpal 16 mm
  forward, towards the thumb) and ``flexion`` moves the hand medio-laterally.
* Foot and toes: mtp_angle > 0 turns the toes down (oblique axis).

Coordinates that no column drives start at :data:`NEUTRAL_POSTURE` (hip adduction,
lumbar bending and rotation 0; elv_angle 90 deg; shoulder_rot 0; deviation 0) and these
*documented rules* complete them (each only when the input does not give the coordinate):

* feet planted (:meth:`Kinematics.level`): the root pitch (unless given) makes the mean
  calcaneus pitch zero (feet flat) or the prescribed heel-up angle; per side, hip_rotation
  keeps the foot's heading at its standing value and subtalar_angle keeps the foot from
  rolling, because the model's oblique ankle/subtalar/knee axes would otherwise turn and
  roll the foot by a few degrees (shipped cycles: hip_rotation -4.5..-0.8 deg, subtalar
  -6.4..0.5 deg);
* toes flat: mtp_angle makes the toes segment level (heel lift: toes stay on the podium);
* grip: wrist ``flexion`` is fixed and pro_sup is turned so that the hand-to-pole hinge
  axis (palm normal) is as close to the world lateral axis as the forearm allows, so the
  pole swings in a near-parasagittal plane and the poles do not cross. The fixed offsets
  are solved once per model so that the hinge axis is exactly lateral in the standing
  posture (shipped model: pro_sup 11.4 deg, flexion 8.1 deg; at pro_sup = flexion = 0 the
  hinge axis is world (0.19, 0.97, -0.14) and the poles would cross during poling);
* pole: ``pole_inclination`` -> pole_angle in closed form (rotation about the hinge axis
  with the tip below and behind as the branch, continuous from frame to frame);
* root position: translated so that each foot's *anchor* stands on z = 0: the forefoot
  contact points when the heel is up, the heel points when the toes are up, the foot's
  midpoint when flat (blended over 2 mm of heel-forefoot height difference). In x the
  forefoot is anchored at L (the heel-to-forefoot distance of the foot laid flat), the
  heel at 0 and the midpoint at L/2, so the heel of the flat foot is the podium origin and
  the forefoot does not move when the heel rises. With different feet the lower foot
  touches and x is averaged.
* ``contact_active``: a contact point is active when it is within ``contact_tol``
  (0.5 mm) of the podium; a lifted heel releases its two points.
"""

from __future__ import annotations

import csv
import math
import os
import re
import weakref
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline, splev, splrep

from .errors import TrialError
from .model import SkierModel, load_skier
from .trial import Trial

DATA_DIR = Path(__file__).resolve().parent.parent / "data" / "trials"
"""Shipped (synthetic) trials, written by ``scripts/make_trials.py``."""

NEUTRAL_POSTURE: dict[str, float] = {
    "hip_adduction_r": 0.0, "hip_rotation_r": 0.0, "subtalar_angle_r": 0.0,
    "hip_adduction_l": 0.0, "hip_rotation_l": 0.0, "subtalar_angle_l": 0.0,
    "lat_bending": 0.0, "axial_rotation": 0.0,
    "elv_angle_r": math.pi / 2, "shoulder_rot_r": 0.0, "pro_sup_r": 0.0,
    "flexion_r": 0.0, "deviation_r": 0.0,
    "elv_angle_l": math.pi / 2, "shoulder_rot_l": 0.0, "pro_sup_l": 0.0,
    "flexion_l": 0.0, "deviation_l": 0.0,
}
"""Starting values [rad] of the coordinates that the sagittal tables do not drive (the
rules of the module docstring then solve hip_rotation, subtalar_angle, mtp_angle and
pro_sup; wrist flexion gets the model's grip offset)."""

CONTACT_TOL = 5e-4
"""A contact point within this height [m] of the podium may carry load."""

MIN_DENSE_HZ = 200.0
ANCHOR_BLEND_M = 2e-3
"""Heel-forefoot height difference [m] over which the x anchor moves from the foot's
midpoint to the forefoot (heel up) or the heel (toes up)."""

SIDED = ("ankle", "knee", "hip", "hip_trunk", "toes", "shoulder", "shoulder_plane",
         "shoulder_rotation", "elbow", "wrist", "hand_to_pole", "pole_inclination")
UNSIDED = ("trunk_curvature", "pelvis_inclination", "trunk_inclination")
LENGTHS = ("root_x", "root_z")
REQUIRED = ("ankle", "knee", "shoulder", "elbow")
ONE_OF = (("hip", "hip_trunk"), ("pole_inclination", "hand_to_pole"))
AT_MOST_ONE = (("pelvis_inclination", "trunk_inclination"),)

MARKER_FRAMES: dict[str, str] = {
    "toe": "toes_r", "ankle": "talus_r", "knee": "tibia_r", "hip": "femur_r",
    "shoulder": "humerus_r", "elbow": "ulna_r", "wrist": "lunate_r", "grip": "pole_r",
    "pole_tip": "pole_tip_r",
}
"""2D marker -> model frame (joint centre) on the right side: MTP, ankle, knee, hip and
glenohumeral centres, humero-ulnar centre, radiocarpal centre (lunate), pole grip (the
hand-to-pole hinge) and pole tip."""

REQUIRED_MARKERS = ("toe", "ankle", "knee", "hip", "shoulder", "elbow", "wrist", "pole_tip")
IK_COORDINATES = ("hip_flexion", "knee_angle", "ankle_angle", "shoulder_elv",
                  "elbow_flexion", "deviation", "pole_angle")

_UNITS = {
    "angle": {"deg": math.pi / 180, "degree": math.pi / 180, "degrees": math.pi / 180,
              "rad": 1.0},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "time": {"s": 1.0, "ms": 1e-3},
    "force": {"N": 1.0, "kN": 1e3},
}
_HEADER = re.compile(r"^\s*([A-Za-z][A-Za-z0-9_]*)\s*(?:\[\s*([^\]]*?)\s*\])?\s*$")


# ====================================================================== tables
@dataclass
class MotionTable:
    """A motion as read from a file: time plus named columns in SI units (rad, m).

    Attributes:
        time: (N,) [s].
        columns: name -> (N,) values. ``kind == "angles"``: the angles-table names with
            explicit sides (``knee_r``, ``knee_l``, ``trunk_curvature``, ...);
            ``kind == "coordinates"``: model joint names and ``root_tx``, ``root_ty``,
            ``root_tz``, ``root_ry`` (root pitch); ``kind == "markers"``:
            ``<marker>_x``, ``<marker>_z`` [m] and optionally ``trunk_curvature``.
        kind: "angles", "coordinates" or "markers".
        source: file name (or "<generated>") used in messages.
        comments: the file's ``#`` lines (without the ``#``).
    """

    time: np.ndarray
    columns: dict[str, np.ndarray]
    kind: str = "angles"
    source: str = "<memory>"
    comments: list[str] = field(default_factory=list)

    @property
    def synthetic(self) -> bool:
        return any(c.strip().lower().startswith("synthetic") for c in self.comments)


def _err(path: object, msg: str) -> TrialError:
    return TrialError(f"{path}: {msg}")


def _parse_header(path: object, cells: list[str], kinds: Mapping[str, str],
                  line: int) -> list[tuple[str, float]]:
    """Column names and SI factors from a header row; ``kinds``: name -> unit kind."""
    out = []
    seen: set[str] = set()
    for cell in cells:
        m = _HEADER.match(cell)
        if not m:
            raise _err(path, f"line {line}: cannot read column header {cell!r} "
                       "(expected 'name [unit]')")
        name, unit = m.group(1), m.group(2)
        if name not in kinds:
            raise _err(path, f"line {line}: unknown column {name!r}; valid columns: "
                       + ", ".join(sorted(kinds)))
        if name in seen:
            raise _err(path, f"line {line}: column {name!r} appears twice")
        seen.add(name)
        kind = kinds[name]
        if unit is None:
            hint = ", ".join(f"'{name} [{u}]'" for u in _UNITS[kind])
            raise _err(path, f"line {line}: column {name!r} has no unit; write e.g. {hint}")
        if unit not in _UNITS[kind]:
            raise _err(path, f"line {line}: column {name!r}: unit [{unit}] is not a {kind} "
                       f"unit; use one of {', '.join(_UNITS[kind])}")
        out.append((name, _UNITS[kind][unit]))
    return out


def _read_rows(path: Path, delimiter: str | None) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """Comment lines and (line number, cells) of the non-comment, non-blank lines."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise _err(path, f"cannot read file: {exc.strerror}") from exc
    comments, rows = [], []
    lines = text.splitlines()
    for k, raw in enumerate(lines):
        s = raw.strip()
        if not s:
            continue
        if s.startswith("#"):
            comments.append(s[1:].strip())
            continue
        if delimiter == ",":
            cells = next(csv.reader([raw]))
        else:
            cells = s.split()
        rows.append((k + 1, [c.strip() for c in cells]))
    return comments, rows


def _numbers(path: object, names: list[str], rows: list[tuple[int, list[str]]],
             factors: list[float]) -> np.ndarray:
    data = np.empty((len(rows), len(names)))
    for i, (line, cells) in enumerate(rows):
        if len(cells) != len(names):
            raise _err(path, f"line {line} (sample {i}): {len(cells)} values, expected "
                       f"{len(names)} ({', '.join(names)})")
        for j, c in enumerate(cells):
            try:
                x = float(c)
            except ValueError:
                x = math.nan
            if not math.isfinite(x):
                raise _err(path, f"column {names[j]!r}, sample {i} (line {line}): value "
                           f"{c!r} is not a finite number")
            data[i, j] = x * factors[j]
    return data


def _check_time(path: object, t: np.ndarray, rows: list[tuple[int, list[str]]]) -> None:
    if len(t) < 2:
        raise _err(path, f"needs at least 2 samples, got {len(t)}")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        i = int(bad[0]) + 1
        raise _err(path, f"column 'time', sample {i} (line {rows[i][0]}): time is not "
                   f"increasing (t = {t[i]:.6g} s after {t[i - 1]:.6g} s)")


def _angle_kinds() -> dict[str, str]:
    kinds = {"time": "time"}
    for n in SIDED:
        for suffix in ("", "_r", "_l"):
            kinds[n + suffix] = "angle"
    for n in UNSIDED:
        kinds[n] = "angle"
    for n in LENGTHS:
        kinds[n] = "length"
    return kinds


def read_angles_table(path: str | os.PathLike[str]) -> MotionTable:
    """Read an angles-table CSV (see the module docstring) into a :class:`MotionTable`."""
    path = Path(path)
    comments, rows = _read_rows(path, ",")
    if not rows:
        raise _err(path, "no header line")
    hline, header = rows[0]
    cols = _parse_header(path, header, _angle_kinds(), hline)
    names = [c[0] for c in cols]
    if "time" not in names:
        raise _err(path, "missing required column 'time' [s]")
    data = _numbers(path, names, rows[1:], [c[1] for c in cols])
    t = data[:, names.index("time")]
    _check_time(path, t, rows[1:])
    raw = {n: data[:, j] for j, n in enumerate(names) if n != "time"}
    out: dict[str, np.ndarray] = {}
    for n in SIDED:
        have = [s for s in ("", "_r", "_l") if n + s in raw]
        if "" in have and len(have) > 1:
            raise _err(path, f"column {n!r} is given both for both sides and as "
                       f"{', '.join(n + s for s in have if s)}; give one form")
        if have == [""]:
            out[n + "_r"] = raw[n]
            out[n + "_l"] = raw[n].copy()
        elif have:
            for s in ("_r", "_l"):
                if n + s not in raw:
                    other = "_l" if s == "_r" else "_r"
                    raise _err(path, f"missing column {n + s!r} (column {n + other!r} is "
                               f"given; sided columns need both sides, or use {n!r})")
                out[n + s] = raw[n + s]
    for n in UNSIDED + LENGTHS:
        if n in raw:
            out[n] = raw[n]
    for n in REQUIRED + ("trunk_curvature",):
        if n + "_r" not in out and n not in out:
            raise _err(path, f"missing required column {n!r}")
    for group in ONE_OF:
        have = [g for g in group if g + "_r" in out]
        if not have:
            raise _err(path, f"missing required column: one of {', '.join(map(repr, group))}")
        if len(have) > 1:
            raise _err(path, f"columns {' and '.join(map(repr, group))} both given; the "
                       "motion is over-determined, give one")
    for group in AT_MOST_ONE:
        have = [g for g in group if g in out]
        if len(have) > 1:
            raise _err(path, f"columns {' and '.join(map(repr, group))} both given with "
                       "'trunk_curvature'; the pelvis pitch is over-determined, give one")
    return MotionTable(t, out, "angles", str(path), comments)


ROOT_MOT = {"root_tx": "length", "root_ty": "length", "root_tz": "length",
            "root_ry": "angle"}


def read_mot(path: str | os.PathLike[str], model: SkierModel) -> MotionTable:
    """Read an OpenSim ``.mot`` / ``.sto`` file of model coordinate names.

    Header lines up to ``endheader`` with ``inDegrees=yes|no`` (required); then a
    tab/space separated line of labels starting with ``time`` and the data rows. Columns
    are model joint names and optionally ``root_tx``, ``root_ty``, ``root_tz`` [m] and
    ``root_ry`` (root pitch, forward +). ``inDegrees`` applies to rotational coordinates.
    """
    path = Path(path)
    comments, rows = _read_rows(path, None)
    in_degrees = None
    k_end = None
    for k, (line, cells) in enumerate(rows):
        s = " ".join(cells)
        if s.lower() == "endheader":
            k_end = k
            break
        m = re.match(r"^\s*indegrees\s*=\s*(\w+)\s*$", s, re.IGNORECASE)
        if m:
            val = m.group(1).lower()
            if val not in ("yes", "no"):
                raise _err(path, f"line {line}: inDegrees must be 'yes' or 'no', got {val!r}")
            in_degrees = val == "yes"
    if k_end is None:
        raise _err(path, "no 'endheader' line (not an OpenSim .mot/.sto file)")
    if in_degrees is None:
        raise _err(path, "header has no 'inDegrees=yes' or 'inDegrees=no' line; the angle "
                   "unit is ambiguous")
    if len(rows) <= k_end + 1:
        raise _err(path, "no column labels after 'endheader'")
    hline, labels = rows[k_end + 1]
    if not labels or labels[0] != "time":
        raise _err(path, f"line {hline}: the first column must be 'time', got "
                   f"{labels[0] if labels else None!r}")
    valid = list(model.joint_names) + list(ROOT_MOT)
    factors = [1.0]
    seen = set()
    for lab in labels[1:]:
        if lab not in valid:
            extra = (" (only the sagittal root pitch root_ry is supported)"
                     if lab in ("root_rx", "root_rz") else "")
            raise _err(path, f"line {hline}: unknown coordinate {lab!r} in column "
                       f"{labels.index(lab)}{extra}; valid names: {', '.join(valid)}")
        if lab in seen:
            raise _err(path, f"line {hline}: column {lab!r} appears twice")
        seen.add(lab)
        kind = ROOT_MOT.get(lab, "angle")
        factors.append(math.pi / 180 if (kind == "angle" and in_degrees) else 1.0)
    data = _numbers(path, labels, rows[k_end + 2:], factors)
    t = data[:, 0]
    _check_time(path, t, rows[k_end + 2:])
    cols = {lab: data[:, j] for j, lab in enumerate(labels) if j > 0}
    return MotionTable(t, cols, "coordinates", str(path), comments)


def load_pole_forces(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """Axial pole forces from CSV: ``time [s]``, ``pole_force_r [N]``, ``pole_force_l [N]``
    (or one ``pole_force [N]`` column for both poles). Returns (time (M,), forces (M, 2))."""
    path = Path(path)
    comments, rows = _read_rows(path, ",")
    if not rows:
        raise _err(path, "no header line")
    kinds = {"time": "time", "pole_force_r": "force", "pole_force_l": "force",
             "pole_force": "force"}
    cols = _parse_header(path, rows[0][1], kinds, rows[0][0])
    names = [c[0] for c in cols]
    if "time" not in names:
        raise _err(path, "missing required column 'time' [s]")
    if "pole_force" in names and ("pole_force_r" in names or "pole_force_l" in names):
        raise _err(path, "give either 'pole_force' or 'pole_force_r' and 'pole_force_l'")
    if "pole_force" not in names:
        for n in ("pole_force_r", "pole_force_l"):
            if n not in names:
                raise _err(path, f"missing required column {n!r} [N]")
    data = _numbers(path, names, rows[1:], [c[1] for c in cols])
    t = data[:, names.index("time")]
    _check_time(path, t, rows[1:])
    if "pole_force" in names:
        f = data[:, [names.index("pole_force")] * 2]
    else:
        f = data[:, [names.index("pole_force_r"), names.index("pole_force_l")]]
    return t, f


def _resample_forces(source: str, ft: np.ndarray, fv: np.ndarray,
                     t_out: np.ndarray) -> np.ndarray:
    """Linear interpolation of the pole forces onto the motion's frames."""
    eps = 1e-9
    lo, hi = float(t_out[0]), float(t_out[-1])
    gaps = []
    if lo < ft[0] - eps:
        gaps.append(f"[{lo:.4f}, {ft[0]:.4f}] s")
    if hi > ft[-1] + eps:
        gaps.append(f"[{ft[-1]:.4f}, {hi:.4f}] s")
    if gaps:
        raise TrialError(f"{source}: the pole forces cover {ft[0]:.4f}..{ft[-1]:.4f} s but "
                         f"the motion spans {lo:.4f}..{hi:.4f} s; not covered: "
                         + " and ".join(gaps))
    return np.column_stack([np.interp(t_out, ft, fv[:, k]) for k in range(fv.shape[1])])


def _fmt_row(vals: list[float], fmt: str) -> str:
    return ",".join(fmt % x for x in vals)


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_angles_table(table: MotionTable, path: str | os.PathLike[str],
                       comments: list[str] | None = None, decimals: int = 6) -> Path:
    """Write an angles table as CSV (angles in degrees, lengths in m, time in s).

    Sided columns whose right and left values are equal are written once, without side.
    """
    if table.kind != "angles":
        raise TrialError(f"{table.source}: only angles tables can be written as CSV")
    path = Path(path)
    header, cols = ["time [s]"], [table.time]
    for n in SIDED:
        if n + "_r" not in table.columns:
            continue
        r, left = table.columns[n + "_r"], table.columns[n + "_l"]
        if np.array_equal(r, left):
            header.append(f"{n} [deg]")
            cols.append(np.degrees(r))
        else:
            header += [f"{n}_r [deg]", f"{n}_l [deg]"]
            cols += [np.degrees(r), np.degrees(left)]
    for n in UNSIDED:
        if n in table.columns:
            header.append(f"{n} [deg]")
            cols.append(np.degrees(table.columns[n]))
    for n in LENGTHS:
        if n in table.columns:
            header.append(f"{n} [m]")
            cols.append(table.columns[n])
    lines = [f"# {c}" for c in (comments if comments is not None else table.comments)]
    lines.append(",".join(header))
    fmt = f"%.{decimals}f"
    data = np.column_stack(cols)
    lines += [_fmt_row(list(row), fmt) for row in data]
    _atomic_write(path, "\n".join(lines) + "\n")
    return path


def write_pole_forces(time: np.ndarray, forces: np.ndarray, path: str | os.PathLike[str],
                      comments: list[str] | None = None) -> Path:
    """Write axial pole forces: ``time [s]``, ``pole_force_r [N]``, ``pole_force_l [N]``."""
    path = Path(path)
    lines = [f"# {c}" for c in (comments or [])]
    lines.append("time [s],pole_force_r [N],pole_force_l [N]")
    for t, f in zip(time, forces, strict=True):
        lines.append(f"{t:.6f},{f[0]:.4f},{f[1]:.4f}")
    _atomic_write(path, "\n".join(lines) + "\n")
    return path


# ====================================================================== kinematics
def quat_pitch(phi: float) -> np.ndarray:
    """Quaternion (x, y, z, w) of a rotation by ``phi`` about the world y axis."""
    return np.array([0.0, math.sin(phi / 2), 0.0, math.cos(phi / 2)])


def _rot_y(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-vector cross product (np.cross is slow for single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _rot_axis(n: np.ndarray, psi: float) -> np.ndarray:
    """Rotation matrix about the unit axis n by psi."""
    c, s = math.cos(psi), math.sin(psi)
    x, y, z = float(n[0]), float(n[1]), float(n[2])
    t = 1.0 - c
    return np.array([[c + t * x * x, t * x * y - s * z, t * x * z + s * y],
                     [t * x * y + s * z, c + t * y * y, t * y * z - s * x],
                     [t * x * z - s * y, t * y * z + s * x, c + t * z * z]])


def _rodrigues(n: np.ndarray, r: np.ndarray, psi: float) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    return r * c + _cross(n, r) * s + n * (float(n @ r) * (1.0 - c))


def _hinge_roots(n: np.ndarray, r0: np.ndarray, w: np.ndarray, b: float) -> list[float]:
    """Angles psi with ``w . Rot(n, psi) r0 = b`` (closed form, 0 or 2 roots)."""
    nr, wn = float(n @ r0), float(w @ n)
    a_ = float(w @ r0) - nr * wn
    b_ = float(w @ _cross(n, r0))
    c_ = nr * wn - b
    rad = math.hypot(a_, b_)
    if rad < 1e-12 or abs(c_) > rad:
        return []
    delta, alpha = math.atan2(b_, a_), math.acos(-c_ / rad)
    return [delta + alpha, delta - alpha]


def _wrap_near(x: float, ref: float) -> float:
    return ref + (x - ref + math.pi) % (2 * math.pi) - math.pi


def _smootherstep(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (u * (6.0 * u - 15.0) + 10.0)


def pitch_of(axis: np.ndarray) -> float:
    """Downward pitch of a forward-pointing axis in the sagittal plane (heel-up +)."""
    return math.atan2(-axis[2], axis[0])


class Kinematics:
    """Forward-kinematics helpers on a private Pinocchio workspace of a model.

    Created by :func:`kinematics` (cached per model); every solve documented in the
    module docstring lives here so that loaders, generator and tests share it.
    """

    def __init__(self, model: SkierModel) -> None:
        self.skier = model
        self.pm = pm = model.model
        self.data = pm.createData()
        self.nframes = pm.nframes
        self.jnames = list(model.joint_names)
        self.qi = {n: 7 + k for k, n in enumerate(self.jnames)}
        self.vi = {n: 6 + k for k, n in enumerate(self.jnames)}
        fid = pm.getFrameId
        self.fid = {n: fid(n) for n in ("pelvis", "torso", "calcn_r", "calcn_l", "toes_r",
                                        "toes_l", "pole_r", "pole_l", "pole_tip_r",
                                        "pole_tip_l")}
        hinges = [f"{j}_{s}" for j in ("mtp_angle", "pole_angle", "subtalar_angle",
                                       "pro_sup", "hip_rotation") for s in "rl"]
        self.jid = {n: pm.getJointId(n) for n in hinges}
        # joint axes in their joint frames (constant): from the Jacobian at neutral
        qf = model.couplings.expand_q(model.neutral())
        pin.computeJointJacobians(pm, self.data, qf)
        self._axis_local = {}
        for n, jid in self.jid.items():
            j = pin.getJointJacobian(pm, self.data, jid, pin.ReferenceFrame.LOCAL)
            ax = j[3:, pm.joints[jid].idx_v]
            self._axis_local[n] = ax / np.linalg.norm(ax)
        pts = model.document.get("contacts", [])
        if not pts:
            raise TrialError(f"{model.muscles_path}: the model has no foot contact points")
        self.contact_names = [p["name"] for p in pts]
        self.contact_body = [fid(p["body"]) for p in pts]
        self.contact_pos = np.array([p["pos"] for p in pts], float)
        self.contact_side = ["l" if p["body"].endswith("_l") else "r" for p in pts]
        self.contact_heel = np.array([p.get("kind", "") == "heel" or "heel" in p["name"]
                                      for p in pts])
        side = np.array(self.contact_side)
        self._heel_sel = {s: (side == s) & self.contact_heel for s in "rl"}
        self._fore_sel = {s: (side == s) & ~self.contact_heel for s in "rl"}
        # heel-to-forefoot distance along the calcaneus x axis (podium x of the forefoot)
        heel = self.contact_pos[self.contact_heel].mean(axis=0)
        fore = self.contact_pos[~self.contact_heel].mean(axis=0)
        self.foot_length = float(fore[0] - heel[0])
        self.grip = {"pro_sup": 0.0, "flexion": 0.0}
        self.fk(self.base_q())
        self._foot_yaw0 = {}
        for s in "rl":
            x = self.data.oMf[self.fid[f"calcn_{s}"]].rotation[:, 0]
            self._foot_yaw0[s] = math.atan2(x[1], x[0])
        self.grip = self._grip_offsets()
        base = self.base_q()
        self._torso0 = self._torso_lean(base)
        grid = np.linspace(model.lower[self.jnames.index("flex_extension")],
                           model.upper[self.jnames.index("flex_extension")], 241)
        curv = []
        for x in grid:
            q = base.copy()
            q[self.qi["flex_extension"]] = x
            curv.append(self._torso_lean(q) - self._torso0)
        curv = np.array(curv)
        if not np.all(np.diff(curv) < 0):
            raise TrialError(f"{model.muscles_path}: trunk curvature is not monotonic in "
                             "flex_extension over its range; cannot invert the lumbar "
                             "couplings")
        self._flex_of_curv = CubicSpline(curv[::-1], grid[::-1])
        self._curv_range = (float(curv[-1]), float(curv[0]))

    # ------------------------------------------------------------------ basics
    def base_q(self) -> np.ndarray:
        """Independent configuration of :data:`NEUTRAL_POSTURE` with the grip offsets
        (pro_sup, wrist flexion of :meth:`_grip_offsets`), root at the origin."""
        q = np.zeros(self.skier.nq)
        q[6] = 1.0
        for n, x in NEUTRAL_POSTURE.items():
            if n in self.qi:
                q[self.qi[n]] = x
        for s in "rl":
            q[self.qi[f"pro_sup_{s}"]] = self.grip["pro_sup"]
            q[self.qi[f"flexion_{s}"]] = self.grip["flexion"]
        return q

    def _grip_offsets(self) -> dict[str, float]:
        """pro_sup and wrist flexion that make the hand-to-pole hinge axis lateral in the
        standing posture (2D Newton, once per model): the pole then swings in a sagittal
        plane when the arm moves in the sagittal plane."""
        x = np.zeros(2)
        ps, fl = self.qi["pro_sup_r"], self.qi["flexion_r"]

        def resid(x):
            q = self.base_q()
            q[ps], q[fl] = x
            self.fk(q)
            n = self.hinge_axis("pole_angle_r")
            return np.array([n[0], n[2]])

        for _ in range(30):
            r = resid(x)
            if np.max(np.abs(r)) < 1e-12:
                break
            jac = np.empty((2, 2))
            for j in range(2):
                dx = np.zeros(2)
                dx[j] = 1e-7
                jac[:, j] = (resid(x + dx) - r) / 1e-7
            x = x - np.linalg.solve(jac, r)
        return {"pro_sup": float(x[0]), "flexion": float(x[1])}

    def fk(self, q: np.ndarray, jacobians: bool = False) -> None:
        qf = self.skier.couplings.expand_q(q)
        if jacobians:
            pin.computeJointJacobians(self.pm, self.data, qf)
        else:
            pin.forwardKinematics(self.pm, self.data, qf)
        pin.updateFramePlacements(self.pm, self.data)

    def frame(self, name: str) -> pin.SE3:
        return self.data.oMf[self.fid[name] if name in self.fid else self.pm.getFrameId(name)]

    def _torso_lean(self, q: np.ndarray) -> float:
        self.fk(q)
        y = self.data.oMf[self.fid["torso"]].rotation[:, 1]
        return math.atan2(y[0], y[2])

    def flex_from_curvature(self, c: float, source: str = "", where: str = "") -> float:
        lo, hi = self._curv_range
        if not lo <= c <= hi:
            raise TrialError(f"{source}: {where}trunk_curvature = {math.degrees(c):.1f} deg "
                             f"is outside the lumbar range {math.degrees(lo):.1f}.."
                             f"{math.degrees(hi):.1f} deg")
        return float(self._flex_of_curv(c))

    def curvature_from_flex(self, flex: float) -> float:
        q = self.base_q()
        q[self.qi["flex_extension"]] = flex
        return self._torso_lean(q) - self._torso0

    def hinge_axis(self, joint: str) -> np.ndarray:
        """World axis of a solved hinge (mtp, pole, subtalar); kinematics must be current."""
        return self.data.oMi[self.jid[joint]].rotation @ self._axis_local[joint]

    def contact_points(self) -> np.ndarray:
        """World positions (n_points, 3) of the contact points (kinematics current)."""
        out = np.empty((len(self.contact_body), 3))
        for k, (f, p) in enumerate(zip(self.contact_body, self.contact_pos, strict=True)):
            out[k] = self.data.oMf[f].act(p)
        return out

    def foot_pitch(self, side: str) -> float:
        return pitch_of(self.data.oMf[self.fid[f"calcn_{side}"]].rotation[:, 0])

    # ------------------------------------------------------------------ placement
    def level(self, q: np.ndarray, pitch: float | None = None, foot_pitch: float = 0.0,
              level_feet: tuple[bool, bool] = (True, True)) -> tuple[np.ndarray, float]:
        """Root pitch and subtalar angles (root at the origin); kinematics left current.

        ``pitch`` None: the root pitch makes the mean calcaneus pitch ``foot_pitch``
        (exact: a root pitch adds to every segment's pitch). ``level_feet``: per side,
        hip_rotation keeps the foot's heading (calcaneus x axis yaw) at its value in the
        standing posture and subtalar_angle makes the calcaneus' lateral axis horizontal
        (no roll): the foot stays planted straight and flat although the model's ankle,
        subtalar and knee axes are oblique. Alternated until all hold.
        """
        q[:3] = 0.0
        ph = 0.0 if pitch is None else pitch
        q[3:7] = quat_pitch(ph)
        self.fk(q)
        # iterate on rotation matrices (no forward kinematics inside the loop): a root
        # pitch d rotates every world frame by R_y(d); a subtalar step psi rotates the
        # calcaneus about the subtalar axis
        rc = {s: self.data.oMf[self.fid[f"calcn_{s}"]].rotation.copy() for s in "rl"}
        ax = {s: self.hinge_axis(f"subtalar_angle_{s}") for s in "rl"}
        axh = {s: self.hinge_axis(f"hip_rotation_{s}") for s in "rl"}
        sides = [s for s, lev in zip("rl", level_feet, strict=True) if lev]
        solve_pitch = pitch is None
        ey = np.array([0.0, 1.0, 0.0])
        # Newton on [pitch?, hip_rotation_s, subtalar_s ...]; residuals: mean foot pitch
        # - target, per side heading error x . w and roll z_z; analytic Jacobian from
        # d(axis vector) = omega x (axis vector) for a small rotation omega
        for _ in range(20):
            res, rows = [], []
            ncol = int(solve_pitch) + 2 * len(sides)
            if solve_pitch:
                row = np.zeros(ncol)
                beta = 0.0
                for s in "rl":
                    x = rc[s][:, 0]
                    beta += 0.5 * pitch_of(x)
                    den = x[0] ** 2 + x[2] ** 2
                    for c, om in ((0, ey),) + tuple(
                            (1 + 2 * sides.index(s) + j, v) for j, v in
                            enumerate((axh[s], ax[s])) if s in sides):
                        dx = _cross(om, x)
                        row[c] += 0.5 * (-dx[2] * x[0] + x[2] * dx[0]) / den
                res.append(beta - foot_pitch)
                rows.append(row)
            for i, s in enumerate(sides):
                yaw0 = self._foot_yaw0[s]
                w = np.array([-math.sin(yaw0), math.cos(yaw0), 0.0])
                x, z = rc[s][:, 0], rc[s][:, 2]
                cols = ([(0, ey)] if solve_pitch else []) + [
                    (int(solve_pitch) + 2 * i, axh[s]), (int(solve_pitch) + 2 * i + 1, ax[s])]
                r_yaw, r_roll = np.zeros(ncol), np.zeros(ncol)
                for c, om in cols:
                    r_yaw[c] = w @ _cross(om, x)
                    r_roll[c] = _cross(om, z)[2]
                res += [float(w @ x), float(z[2])]
                rows += [r_yaw, r_roll]
            res = np.array(res)
            if not len(res) or np.max(np.abs(res)) < 1e-13:
                break
            step = -np.linalg.solve(np.array(rows), res)
            for i, s in enumerate(sides):
                dh, ds = step[int(solve_pitch) + 2 * i: int(solve_pitch) + 2 * i + 2]
                q[self.qi[f"hip_rotation_{s}"]] += dh
                q[self.qi[f"subtalar_angle_{s}"]] += ds
                rh = _rot_axis(axh[s], dh)
                rc[s] = rh @ _rot_axis(ax[s], ds) @ rc[s]
                ax[s] = rh @ ax[s]
            if solve_pitch:
                ph += step[0]
                ry = _rot_y(step[0])
                for s in "rl":
                    rc[s], ax[s], axh[s] = ry @ rc[s], ry @ ax[s], ry @ axh[s]
        q[3:7] = quat_pitch(ph)
        self.fk(q)
        return q, ph

    def place(self, q: np.ndarray, pitch: float | None = None, foot_pitch: float = 0.0,
              toes_flat: tuple[bool, bool] = (True, True),
              pole: tuple[str, tuple[float, float]] | None = None,
              root_x: float | None = None, root_z: float | None = None,
              prev_pole: tuple[float, float] | None = None, contact_tol: float = CONTACT_TOL,
              where: str = "", source: str = "",
              level_feet: tuple[bool, bool] = (True, True),
              grip: tuple[bool, bool] = (True, True)
              ) -> tuple[np.ndarray, np.ndarray, dict]:
        """Complete a configuration: root pitch, toes, pole hinges, root position.

        Args:
            q: independent configuration with the joint values set (root ignored).
            pitch: root pitch [rad] (forward +); None: solved so that the mean calcaneus
                pitch equals ``foot_pitch`` (0 = feet flat).
            toes_flat: per side (r, l), solve mtp_angle so that the toes lie level.
            level_feet: per side, solve subtalar_angle so that the foot does not roll
                (medial and lateral contact points at the same height).
            grip: per side, solve pro_sup so that the hand-to-pole hinge axis is as
                close to the world lateral axis as the forearm allows (grip rule: the
                pole swings in a near-parasagittal plane).
            pole: ("inclination", (r, l)) pole axis vs vertical [rad] in the sagittal plane,
                or ("tip_z", (z_r, z_l)) tip heights [m]; None: pole_angle as given.
            root_x, root_z: root position overrides [m].
            prev_pole: previous pole_angle values (continuity of the solved branch).
        Returns:
            (q, contact_active, info) with info["pitch"], info["pole_inclination"],
            info["foot_pitch"].
        """
        q = np.array(q, float)
        q, pitch = self.level(q, pitch, foot_pitch, level_feet)
        info: dict[str, Any] = {"pitch": pitch}
        for s, flat in zip("rl", toes_flat, strict=True):
            if not flat:
                continue
            x = self.data.oMf[self.fid[f"toes_{s}"]].rotation[:, 0]
            n = self.hinge_axis(f"mtp_angle_{s}")
            roots = [r for r in _hinge_roots(n, x, np.array([0.0, 0.0, 1.0]), 0.0)
                     if _rodrigues(n, x, r)[0] > 0]
            if roots:
                psi = min((_wrap_near(r, 0.0) for r in roots), key=abs)
                q[self.qi[f"mtp_angle_{s}"]] += psi
        if any(grip):
            for s, gr in zip("rl", grip, strict=True):
                if not gr:
                    continue
                # turn the forearm (pro_sup) so that the hinge axis n is as close to the
                # world lateral axis as possible: maximize sign * n_y(psi) in closed form
                n = self.hinge_axis(f"pole_angle_{s}")
                a = self.hinge_axis(f"pro_sup_{s}")
                sgn = 1.0 if n[1] >= 0 else -1.0
                an = float(a @ n)
                amp_c = sgn * (n[1] - a[1] * an)
                amp_s = sgn * _cross(a, n)[1]
                if math.hypot(amp_c, amp_s) > 1e-9:
                    q[self.qi[f"pro_sup_{s}"]] += math.atan2(amp_s, amp_c)
            self.fk(q)
        pts = self.contact_points()
        dz, dxs = [], []
        for s in "rl":
            heel = pts[self._heel_sel[s]].mean(axis=0)
            fore = pts[self._fore_sel[s]].mean(axis=0)
            dz.append(-min(heel[2], fore[2]))
            # x anchor: heel up -> forefoot at x = L; toes up -> heel at x = 0; flat ->
            # the foot's midpoint at L / 2, where L is the heel-to-forefoot x distance the
            # foot would have if laid flat (same heading), so the three rules agree to
            # second order in the foot pitch; blended over ANCHOR_BLEND_M of height.
            d = fore - heel
            horiz = math.hypot(d[0], d[1])
            flat_len = float(np.linalg.norm(d)) * (d[0] / horiz if horiz > 0 else 1.0)
            h = d[2] * -1.0
            mid = flat_len / 2 - 0.5 * (heel[0] + fore[0])
            w_f = _smootherstep(h / ANCHOR_BLEND_M)
            w_h = _smootherstep(-h / ANCHOR_BLEND_M)
            dxs.append(mid + w_f * (flat_len - fore[0] - mid) + w_h * (-heel[0] - mid))
        q[0] = float(np.mean(dxs)) if root_x is None else root_x
        q[2] = float(max(dz)) if root_z is None else root_z
        info["pole_inclination"] = [math.nan, math.nan]
        if pole is not None:
            mode, targets = pole
            for k, s in enumerate("rl"):
                jn = f"pole_angle_{s}"
                n = self.hinge_axis(jn)
                m_pole = self.data.oMf[self.fid[f"pole_{s}"]]
                if mode == "inclination":
                    inc = targets[k]
                    r0 = m_pole.rotation[:, 0]
                    w = np.array([math.cos(inc), 0.0, -math.sin(inc)])
                    down = np.array([math.sin(inc), 0.0, math.cos(inc)])
                    roots = [r for r in _hinge_roots(n, r0, w, 0.0)
                             if _rodrigues(n, r0, r) @ down < 0]
                    what = f"pole_inclination_{s} = {math.degrees(inc):.2f} deg"
                else:
                    tip = self.data.oMf[self.fid[f"pole_tip_{s}"]].translation
                    r0 = tip - m_pole.translation
                    zj = m_pole.translation[2] + q[2]
                    roots = [r for r in _hinge_roots(n, r0, np.array([0.0, 0.0, 1.0]),
                                                     targets[k] - zj)
                             if _rodrigues(n, r0, r)[0] < 0]
                    what = f"pole tip height {targets[k]:.3f} m"
                if not roots:
                    raise TrialError(f"{source}: {where}{what} cannot be reached by rotating "
                                     f"{jn} about the hand's palm normal (world axis "
                                     f"{np.round(n, 3).tolist()})")
                cur = q[self.qi[jn]]
                ref = cur if prev_pole is None else prev_pole[k]
                vals = [_wrap_near(cur + r, ref) for r in roots]
                q[self.qi[jn]] = min(vals, key=lambda v: abs(v - ref))
                psi = q[self.qi[jn]] - cur
                d = _rodrigues(n, m_pole.rotation[:, 0], psi)
                info["pole_inclination"][k] = math.atan2(-d[0], -d[2])
        z = pts[:, 2] + q[2]
        active = z <= contact_tol
        info["foot_pitch"] = (self.foot_pitch("r"), self.foot_pitch("l"))
        info["contact_z"] = z
        return q, active, info


_KIN_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def kinematics(model: SkierModel) -> Kinematics:
    """The cached :class:`Kinematics` of a model (rebuilt if frames were added)."""
    k = _KIN_CACHE.get(model)
    if k is None or k.nframes != model.model.nframes:
        k = Kinematics(model)
        _KIN_CACHE[model] = k
    return k


# ====================================================================== mapping
def _map_angles(kin: Kinematics, row: dict[str, float], prev: tuple[float, float] | None,
                where: str, source: str, contact_tol: float, foot_pitch: float = 0.0,
                pole_override: tuple[str, tuple[float, float]] | None = None):
    q = kin.base_q()
    qi = kin.qi
    curv = row["trunk_curvature"]
    q[qi["flex_extension"]] = kin.flex_from_curvature(curv, source, where)
    toes_flat = []
    for s in "rl":
        q[qi[f"ankle_angle_{s}"]] = row[f"ankle_{s}"]
        q[qi[f"knee_angle_{s}"]] = row[f"knee_{s}"]
        hip = row.get(f"hip_{s}")
        q[qi[f"hip_flexion_{s}"]] = hip if hip is not None else row[f"hip_trunk_{s}"] - curv
        q[qi[f"shoulder_elv_{s}"]] = row[f"shoulder_{s}"]
        q[qi[f"elv_angle_{s}"]] = row.get(f"shoulder_plane_{s}", math.pi / 2)
        q[qi[f"shoulder_rot_{s}"]] = row.get(f"shoulder_rotation_{s}", 0.0)
        q[qi[f"elbow_flexion_{s}"]] = row[f"elbow_{s}"]
        q[qi[f"deviation_{s}"]] = row.get(f"wrist_{s}", 0.0)
        if f"hand_to_pole_{s}" in row:
            q[qi[f"pole_angle_{s}"]] = row[f"hand_to_pole_{s}"]
        elif prev is not None:
            q[qi[f"pole_angle_{s}"]] = prev["rl".index(s)]
        if f"toes_{s}" in row:
            q[qi[f"mtp_angle_{s}"]] = row[f"toes_{s}"]
            toes_flat.append(False)
        else:
            toes_flat.append(True)
    if "pelvis_inclination" in row:
        pitch = row["pelvis_inclination"]
    elif "trunk_inclination" in row:
        pitch = row["trunk_inclination"] - curv
    else:
        pitch = None
    pole = pole_override
    if pole is None and "pole_inclination_r" in row:
        pole = ("inclination", (row["pole_inclination_r"], row["pole_inclination_l"]))
    return kin.place(q, pitch=pitch, foot_pitch=foot_pitch, toes_flat=tuple(toes_flat),
                     pole=pole,
                     root_x=row.get("root_x"), root_z=row.get("root_z"), prev_pole=prev,
                     contact_tol=contact_tol, where=where, source=source)


def _map_coordinates(kin: Kinematics, row: dict[str, float], where: str, source: str,
                     contact_tol: float):
    q = kin.base_q()
    for n, x in row.items():
        if n in kin.qi:
            q[kin.qi[n]] = x
    toes_flat = tuple(f"mtp_angle_{s}" not in row for s in "rl")
    level = tuple(f"subtalar_angle_{s}" not in row and f"hip_rotation_{s}" not in row
                  for s in "rl")
    grip = tuple(f"pro_sup_{s}" not in row for s in "rl")
    q, active, info = kin.place(q, pitch=row.get("root_ry"), toes_flat=toes_flat,
                                level_feet=level, grip=grip,
                                root_x=row.get("root_tx"), root_z=row.get("root_tz"),
                                contact_tol=contact_tol, where=where, source=source)
    if "root_ty" in row:
        q[1] = row["root_ty"]
    return q, active, info


# ====================================================================== splines
def _smoothing_for(smoothing, name: str) -> float:
    if smoothing is None:
        return 0.0
    if isinstance(smoothing, Mapping):
        base = name[:-2] if name[-2:] in ("_r", "_l") else name
        return float(smoothing.get(name, smoothing.get(base, 0.0)))
    return float(smoothing)


class _Splines:
    """Quintic FITPACK splines of columns over one time base (periodic or not)."""

    def __init__(self, t: np.ndarray, columns: dict[str, np.ndarray], periodic: bool,
                 period: float | None, smoothing=None, k: int = 5) -> None:
        self.periodic = periodic
        self.t0 = float(t[0])
        self.period = period
        n = len(t)
        if n < k + 1:
            raise TrialError(f"at least {k + 1} samples are needed for the quintic spline, "
                             f"got {n}")
        if periodic:
            tt = np.append(t, t[0] + period)
        self.tck = {}
        for name, y in columns.items():
            sig = _smoothing_for(smoothing, name)
            if periodic:
                yy = np.append(y, y[0])
                self.tck[name] = splrep(tt, yy, k=k, s=n * sig ** 2, per=1)
            else:
                self.tck[name] = splrep(t, y, k=k, s=n * sig ** 2)

    def __call__(self, name: str, t: np.ndarray, der: int = 0) -> np.ndarray:
        if self.periodic:
            t = self.t0 + (np.asarray(t) - self.t0) % self.period
        return splev(t, self.tck[name], der=der)


def _period_of(table: MotionTable) -> tuple[float, int]:
    """Period of a cycle table and the number of rows to use (a repeated last row dropped)."""
    t = table.time
    n = len(t)
    same = all(np.isclose(c[-1], c[0], rtol=0.0, atol=1e-9) for c in table.columns.values())
    if same and n > 2:
        return float(t[-1] - t[0]), n - 1
    return float((t[-1] - t[0]) * n / (n - 1)), n


def trial_from_table(table: MotionTable, model: SkierModel, pole_forces=None,
                     rate_hz: float | None = None, smoothing=None, periodic: bool = True,
                     name: str | None = None, synthetic: bool | None = None,
                     metadata: dict[str, Any] | None = None,
                     contact_tol: float = CONTACT_TOL,
                     min_dense_hz: float | None = MIN_DENSE_HZ, _mapped=None) -> Trial:
    """The shared pipeline: table -> splines -> mapping on a dense grid -> q, v, a.

    Args:
        table: a :class:`MotionTable` ("angles" or "coordinates").
        pole_forces: path of a pole-force CSV, or (time (M,), forces (M, 2)), or None.
        rate_hz: output frame rate; None: the table's own samples.
        smoothing: None (interpolating spline) or the RMS residual allowed per sample,
            in the column's SI unit (rad, m); a dict maps column names to values.
        periodic: the table is one cycle; its end joins its start (periodic splines).
        min_dense_hz: the mapping is evaluated at least at this rate between the output
            frames before the second spline (None: at the output frames only).
        _mapped: internal (generator): (q, active, pitch, inclination) already mapped at
            the table's samples; used with ``min_dense_hz=None`` and ``rate_hz=None``.
    """
    kin = kinematics(model)
    src = table.source
    if periodic:
        period, nrows = _period_of(table)
    else:
        period, nrows = None, len(table.time)
    t_tab = table.time[:nrows]
    cols = {n: np.asarray(c, float)[:nrows] for n, c in table.columns.items()}
    spl = _Splines(t_tab, cols, periodic, period, smoothing)
    t0 = float(t_tab[0])
    # output frames
    if rate_hz is None:
        t_out = t_tab.copy()
    else:
        if not rate_hz > 0:
            raise TrialError(f"{src}: rate_hz must be positive, got {rate_hz!r}")
        if periodic:
            n_out = max(int(round(period * rate_hz)), 6)
            t_out = t0 + np.arange(n_out) * (period / n_out)
        else:
            n_out = int(math.floor((t_tab[-1] - t0) * rate_hz + 1e-9)) + 1
            t_out = t0 + np.arange(n_out) / rate_hz
    # dense grid containing the output frames
    ends = np.append(t_out[1:], t0 + period) if periodic else t_out[1:]
    gaps = ends - t_out[: len(ends)]
    m = 1 if not min_dense_hz else max(1, int(math.ceil(float(np.max(gaps)) * min_dense_hz
                                                           - 1e-9)))
    if periodic:
        dense = (t_out[:, None] + gaps[:, None] * (np.arange(m) / m)[None, :]).ravel()
        out_idx = np.arange(len(t_out)) * m
    else:
        dense = np.append((t_out[:-1, None] + gaps[:, None] * (np.arange(m) / m)[None, :])
                          .ravel(), t_out[-1])
        out_idx = np.arange(len(t_out)) * m
    values = {n: spl(n, dense) for n in cols}
    nq = model.nq
    qd = np.empty((len(dense), nq))
    pitch = np.empty(len(dense))
    act = np.empty((len(dense), len(kin.contact_names)), bool)
    incl = np.full((len(dense), 2), np.nan)
    prev = None
    if _mapped is not None:
        if m != 1 or rate_hz is not None or len(dense) != len(_mapped[0]):
            raise TrialError("internal: pre-mapped samples need min_dense_hz=None, rate_hz=None")
        qd[:], act[:], pitch[:], incl[:] = _mapped
    for k in range(len(dense) if _mapped is None else 0):
        row = {n: float(v[k]) for n, v in values.items()}
        where = f"t = {dense[k]:.4f} s: "
        if table.kind == "angles":
            q, a_k, info = _map_angles(kin, row, prev, where, src, contact_tol)
        else:
            q, a_k, info = _map_coordinates(kin, row, where, src, contact_tol)
        prev = (q[kin.qi["pole_angle_r"]], q[kin.qi["pole_angle_l"]])
        qd[k], act[k], pitch[k], incl[k] = q, a_k, info["pitch"], info["pole_inclination"]
    # second spline: model coordinates on the dense grid
    names = ["x", "y", "z", "pitch"] + kin.jnames
    series = np.column_stack([qd[:, 0], qd[:, 1], qd[:, 2], np.unwrap(pitch), qd[:, 7:]])
    if periodic:
        cs = _Splines(dense, {nm: series[:, j] for j, nm in enumerate(names)}, True, period)
    else:
        cs = _Splines(dense, {nm: series[:, j] for j, nm in enumerate(names)}, False, None)
    d1 = np.column_stack([cs(nm, t_out, 1) for nm in names])
    d2 = np.column_stack([cs(nm, t_out, 2) for nm in names])
    q_out = qd[out_idx]
    n = len(t_out)
    v = np.empty((n, model.nv))
    a = np.empty((n, model.nv))
    for i in range(n):
        rot = _rot_y(pitch[out_idx[i]])
        pd, pdd = d1[i, :3], d2[i, :3]
        om = np.array([0.0, d1[i, 3], 0.0])
        vl = rot.T @ pd
        v[i, :3], v[i, 3:6], v[i, 6:] = vl, om, d1[i, 4:]
        a[i, :3] = rot.T @ pdd - _cross(om, vl)
        a[i, 3:6] = [0.0, d2[i, 3], 0.0]
        a[i, 6:] = d2[i, 4:]
    # pole forces
    pf = None
    force_src = None
    if pole_forces is not None:
        if isinstance(pole_forces, (str, os.PathLike)):
            ft, fv = load_pole_forces(pole_forces)
            force_src = str(pole_forces)
        else:
            ft, fv = (np.asarray(x, float) for x in pole_forces)
            force_src = "<pole forces>"
        pf = _resample_forces(force_src, ft, fv, t_out)
    meta = {
        "source": src, "kind": table.kind, "columns": sorted(table.columns),
        "periodic": periodic, "period_s": period, "spline": "FITPACK quintic (k=5)"
        + (" periodic" if periodic else ""),
        "smoothing": smoothing if not isinstance(smoothing, Mapping) else dict(smoothing),
        "dense_factor": m, "contact_tol_m": contact_tol, "pole_force_source": force_src,
        "contact_names": list(kin.contact_names),
        "pole_inclination_rad": incl[out_idx].tolist(),
        "comments": list(table.comments),
    }
    meta.update(metadata or {})
    syn = table.synthetic if synthetic is None else synthetic
    return Trial(name=name or Path(src).stem, time=t_out, q=q_out, v=v, a=a,
                 joint_names=list(model.joint_names), pole_force=pf,
                 contact_active=act[out_idx], synthetic=syn, metadata=meta)


# ====================================================================== loaders
def load_angles(path: str | os.PathLike[str], model: SkierModel | None = None,
                pole_forces: str | os.PathLike[str] | tuple | None = None,
                rate_hz: float | None = None, smoothing=None, periodic: bool = True,
                contact_tol: float = CONTACT_TOL) -> Trial:
    """A trial from sagittal joint angles (CSV) or model coordinates (OpenSim .mot/.sto).

    Args:
        path: angles-table CSV (columns: see the module docstring) or ``.mot``/``.sto``.
        model: the skier (default :func:`load_skier`).
        pole_forces: pole-force CSV (``time [s]``, ``pole_force_r [N]``,
            ``pole_force_l [N]``, any rate), resampled linearly onto the motion's frames;
            it must cover the motion's time span.
        rate_hz: output frame rate (None: the file's samples).
        smoothing: None = interpolating quintic spline; float = RMS residual per sample in
            SI units (rad, m) for a smoothing spline; dict per column name.
        periodic: the file holds one cycle (last row = last sample before the cycle
            repeats; a last row equal to the first is dropped); splines are periodic.
        contact_tol: height [m] below which a contact point is active.
    Raises:
        TrialError: naming the file, column and sample for unreadable input.
    """
    model = model or load_skier()
    p = Path(path)
    if p.suffix.lower() in (".mot", ".sto"):
        table = read_mot(p, model)
    else:
        table = read_angles_table(p)
    return trial_from_table(table, model, pole_forces=pole_forces, rate_hz=rate_hz,
                            smoothing=smoothing, periodic=periodic, contact_tol=contact_tol)


def read_markers(path: str | os.PathLike[str]) -> MotionTable:
    """Read a 2D marker CSV: ``time [s]``, ``<marker>_x [m]``, ``<marker>_z [m]`` for the
    markers of :data:`MARKER_FRAMES`, optional ``trunk_curvature [deg]``."""
    path = Path(path)
    comments, rows = _read_rows(path, ",")
    if not rows:
        raise _err(path, "no header line")
    kinds = {"time": "time", "trunk_curvature": "angle"}
    for mk in MARKER_FRAMES:
        kinds[mk + "_x"] = "length"
        kinds[mk + "_z"] = "length"
    cols = _parse_header(path, rows[0][1], kinds, rows[0][0])
    names = [c[0] for c in cols]
    if "time" not in names:
        raise _err(path, "missing required column 'time' [s]")
    for mk in MARKER_FRAMES:
        for ax in ("_x", "_z"):
            if mk in REQUIRED_MARKERS and mk + ax not in names:
                raise _err(path, f"missing required column {mk + ax!r} [m]")
        if (mk + "_x" in names) != (mk + "_z" in names):
            raise _err(path, f"marker {mk!r} needs both {mk}_x and {mk}_z")
    data = _numbers(path, names, rows[1:], [c[1] for c in cols])
    t = data[:, names.index("time")]
    _check_time(path, t, rows[1:])
    return MotionTable(t, {n: data[:, j] for j, n in enumerate(names) if n != "time"},
                       "markers", str(path), comments)


def solve_markers(table: MotionTable, model: SkierModel, trunk_curvature: float = 0.0,
                  fixed: Mapping[str, float] | None = None, max_residual: float = 0.02,
                  damping: float = 1e-3) -> tuple[MotionTable, np.ndarray]:
    """Inverse kinematics of 2D joint centres (the seed's "2D dummy" mapping).

    Per sample, damped least squares (Levenberg-Marquardt on Pinocchio frame Jacobians,
    warm-started from the previous sample) on the x-z positions of the right-side joint
    centres of :data:`MARKER_FRAMES`; unknowns: root x, z, pitch and the sagittal
    coordinates :data:`IK_COORDINATES` (left = right, out-of-plane coordinates at
    :data:`NEUTRAL_POSTURE` or ``fixed``); trunk curvature from the file's column or the
    ``trunk_curvature`` argument [rad] (it is not observable from joint centres alone).

    Returns (coordinates table with root_ry, per-sample max marker residual [m]).
    """
    kin = kinematics(model)
    pm, data = kin.pm, kin.data
    src = table.source
    markers = [mk for mk in MARKER_FRAMES if mk + "_x" in table.columns]
    fids = [pm.getFrameId(MARKER_FRAMES[mk]) for mk in markers]
    target = np.stack([np.column_stack([table.columns[mk + "_x"], table.columns[mk + "_z"]])
                       for mk in markers], axis=1)  # (N, n_markers, 2)
    base = kin.base_q()
    for n, x in (fixed or {}).items():
        if n not in kin.qi:
            raise TrialError(f"{src}: fixed coordinate {n!r} is not a model joint; valid: "
                             + ", ".join(kin.jnames))
        base[kin.qi[n]] = x
    if "trunk_curvature" in table.columns:
        curv = table.columns["trunk_curvature"]
    else:
        curv = np.full(len(table.time), float(trunk_curvature))
    joints = [f"{c}_r" for c in IK_COORDINATES]
    level = tuple(not (fixed and (f"subtalar_angle_{s}" in fixed
                                  or f"hip_rotation_{s}" in fixed)) for s in "rl")
    grip = tuple(not (fixed and f"pro_sup_{s}" in fixed) for s in "rl")
    n_u = 3 + len(joints)
    u = np.zeros(n_u)
    hip0 = target[0, markers.index("hip")]
    u[:3] = [hip0[0] + 0.056, hip0[1] + 0.08, 0.2]
    u[3:] = [0.4, 0.3, 0.1, 0.6, 0.6, 0.0, -1.4]
    cp = model.couplings

    def config(u: np.ndarray, k: int) -> np.ndarray:
        q = base.copy()
        q[kin.qi["flex_extension"]] = kin.flex_from_curvature(float(curv[k]), src,
                                                              f"sample {k}: ")
        for j, jn in enumerate(joints):
            q[kin.qi[jn]] = u[3 + j]
            q[kin.qi[jn[:-2] + "_l"]] = u[3 + j]
        q, _, _ = kin.place(q, pitch=float(u[2]), level_feet=level, grip=grip,
                            root_x=float(u[0]), root_z=float(u[1]), where=f"sample {k}: ",
                            source=src)
        return q

    cols = [kin.vi[jn] for jn in joints]
    out = {n: np.empty(len(table.time)) for n in kin.jnames}
    root_ry = np.empty(len(table.time))
    resid = np.empty(len(table.time))
    for k in range(len(table.time)):
        lam = damping
        err_prev = math.inf
        for _ in range(100):
            q = config(u, k)
            qf = cp.expand_q(q)
            pin.computeJointJacobians(pm, data, qf)
            pin.updateFramePlacements(pm, data)
            g = cp.jacobian(q)
            r = np.empty(2 * len(markers))
            jac = np.zeros((2 * len(markers), n_u))
            for i, f in enumerate(fids):
                p = data.oMf[f].translation
                r[2 * i], r[2 * i + 1] = target[k, i] - p[[0, 2]]
                jf = pin.getFrameJacobian(pm, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                jg = np.asarray((g.T @ jf[:3].T).T)
                rel = p - q[:3]
                jac[2 * i, :3] = [1.0, 0.0, rel[2]]
                jac[2 * i + 1, :3] = [0.0, 1.0, -rel[0]]
                jac[2 * i, 3:] = jg[0, cols]
                jac[2 * i + 1, 3:] = jg[2, cols]
            err = float(r @ r)
            step = np.linalg.solve(jac.T @ jac + lam ** 2 * np.eye(n_u), jac.T @ r)
            u = u + step
            if np.max(np.abs(step)) < 1e-10 or abs(err_prev - err) < 1e-16:
                break
            err_prev = err
        q = config(u, k)
        qf = cp.expand_q(q)
        pin.forwardKinematics(pm, data, qf)
        pin.updateFramePlacements(pm, data)
        res = [float(np.linalg.norm(target[k, i] - data.oMf[f].translation[[0, 2]]))
               for i, f in enumerate(fids)]
        resid[k] = max(res)
        if resid[k] > max_residual:
            worst = markers[int(np.argmax(res))]
            raise TrialError(f"{src}: sample {k} (t = {table.time[k]:.4f} s): the model's "
                             f"joint centres cannot follow the markers (marker {worst!r} is "
                             f"{resid[k] * 1000:.1f} mm away, limit {max_residual * 1000:.0f}"
                             " mm); check units or scale the model to the athlete")
        # revolute coordinates are equivalent modulo 2 pi: keep them continuous from
        # sample to sample, the first sample in (-pi, pi]
        for j in range(2, n_u):
            ref = 0.0 if k == 0 else (root_ry[k - 1] if j == 2 else out[joints[j - 3]][k - 1])
            u[j] = _wrap_near(float(u[j]), ref)
        q = config(u, k)
        for n in kin.jnames:
            out[n][k] = q[kin.qi[n]]
        root_ry[k] = u[2]
    derived = {"mtp_angle_r", "mtp_angle_l"}
    derived |= {f"{j}_{s}" for s, lev in zip("rl", level, strict=True) if lev
                for j in ("subtalar_angle", "hip_rotation")}
    derived |= {f"pro_sup_{s}" for s, gr in zip("rl", grip, strict=True) if gr}
    cols_out = {n: out[n] for n in kin.jnames if n not in derived}
    cols_out["root_ry"] = root_ry
    return MotionTable(table.time.copy(), cols_out, "coordinates", src,
                       list(table.comments)), resid


def load_markers(path: str | os.PathLike[str], model: SkierModel | None = None,
                 pole_forces: str | os.PathLike[str] | tuple | None = None,
                 rate_hz: float | None = None, smoothing=None, periodic: bool = True,
                 trunk_curvature: float = 0.0, fixed: Mapping[str, float] | None = None,
                 max_residual: float = 0.02, contact_tol: float = CONTACT_TOL) -> Trial:
    """A trial from 2D joint-centre trajectories (digitized sagittal video).

    Markers (CSV ``<name>_x [m]``, ``<name>_z [m]``, world x forward, z up): toe (MTP),
    ankle, knee, hip, shoulder, elbow, wrist, pole_tip, optional grip; optional column
    ``trunk_curvature [deg]`` (the seed measured spine curvature separately; otherwise
    the constant ``trunk_curvature`` [rad]). :func:`solve_markers` maps them onto the 3D
    model in a parasagittal plane (left = right); then the root pitch found is kept, the
    root is re-placed so the feet stand on the podium (the video's absolute position is
    not used), the toes are laid flat, and the coordinates go through the same spline
    pipeline as :func:`load_angles`.
    """
    model = model or load_skier()
    table = read_markers(path)
    coords, resid = solve_markers(table, model, trunk_curvature=trunk_curvature, fixed=fixed,
                                  max_residual=max_residual)
    return trial_from_table(coords, model, pole_forces=pole_forces, rate_hz=rate_hz,
                            smoothing=smoothing, periodic=periodic, contact_tol=contact_tol,
                            metadata={"marker_residual_max_m": float(resid.max()),
                                      "markers": sorted(c[:-2] for c in table.columns
                                                        if c.endswith("_x"))})


def markers_from_trial(trial: Trial, model: SkierModel,
                       markers: tuple[str, ...] = tuple(MARKER_FRAMES)) -> MotionTable:
    """The x-z positions of the model's joint centres along a trial (a marker table)."""
    kin = kinematics(model)
    cols: dict[str, np.ndarray] = {}
    pos = np.empty((trial.n_frames, len(markers), 3))
    for k in range(trial.n_frames):
        kin.fk(trial.q[k])
        for i, mk in enumerate(markers):
            pos[k, i] = kin.frame(MARKER_FRAMES[mk]).translation
    for i, mk in enumerate(markers):
        cols[mk + "_x"] = pos[:, i, 0]
        cols[mk + "_z"] = pos[:, i, 2]
    cols["trunk_curvature"] = np.array(
        [kin.curvature_from_flex(x) for x in trial.q[:, kin.qi["flex_extension"]]])
    return MotionTable(trial.time.copy(), cols, "markers", f"<markers of {trial.name}>")


def write_markers(table: MotionTable, path: str | os.PathLike[str],
                  comments: list[str] | None = None) -> Path:
    """Write a marker table as CSV (positions in m, trunk curvature in deg)."""
    header, cols = ["time [s]"], [table.time]
    for n, c in table.columns.items():
        if n == "trunk_curvature":
            header.append("trunk_curvature [deg]")
            cols.append(np.degrees(c))
        else:
            header.append(f"{n} [m]")
            cols.append(c)
    lines = [f"# {c}" for c in (comments or table.comments)]
    lines.append(",".join(header))
    lines += [_fmt_row(list(r), "%.7f") for r in np.column_stack(cols)]
    _atomic_write(Path(path), "\n".join(lines) + "\n")
    return Path(path)


def write_mot(trial: Trial, path: str | os.PathLike[str], model: SkierModel,
              in_degrees: bool = True) -> Path:
    """Write a trial's configurations as an OpenSim ``.mot`` file of model coordinates
    (joints, ``root_tx``, ``root_tz`` [m], ``root_ry`` root pitch)."""
    kin = kinematics(model)
    labels = ["time", "root_tx", "root_tz", "root_ry"] + kin.jnames
    f = 180 / math.pi if in_degrees else 1.0
    pitch = np.array([2 * math.atan2(q[4], q[6]) for q in trial.q])
    data = np.column_stack([trial.time, trial.q[:, 0], trial.q[:, 2], pitch * f,
                            trial.q[:, 7:] * f])
    lines = [trial.name, "version=1", f"nRows={len(data)}", f"nColumns={len(labels)}",
             f"inDegrees={'yes' if in_degrees else 'no'}", "endheader", "\t".join(labels)]
    lines += ["\t".join(f"{x:.10g}" for x in row) for row in data]
    _atomic_write(Path(path), "\n".join(lines) + "\n")
    return Path(path)


# ====================================================================== generated
def double_poling(model: SkierModel | None = None, style: str = "heel_lift",
                  elbow: str = "medium", cycle_time: float = 1.2, rate_hz: float = 50.0,
                  body_height: float | None = None,
                  peak_pole_force: float | None = None) -> Trial:
    """The parametric (synthetic) double-poling cycle; see :mod:`skier_pin.generate`."""
    from .generate import double_poling as _dp

    return _dp(model=model, style=style, elbow=elbow, cycle_time=cycle_time,
               rate_hz=rate_hz, body_height=body_height, peak_pole_force=peak_pole_force)


def load_shipped(style: str = "heel_lift", elbow: str = "medium",
                 model: SkierModel | None = None, rate_hz: float | None = None) -> Trial:
    """A shipped synthetic trial from ``data/trials`` (angles CSV + pole-force CSV)."""
    from .generate import load_shipped as _ls

    return _ls(style=style, elbow=elbow, model=model, rate_hz=rate_hz)
