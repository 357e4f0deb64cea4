"""Self-contained HTML reports of one trial and of a style comparison.

:func:`write_report` writes ``report.html`` for one :class:`~skier_pin.simulate.Result`:
header (trial, SYNTHETIC DATA banner, model counts, settings), the study metrics with
units, failed frames and the worst residual, and figures (pole forces with the impulse
shaded, joint angles, an activation map by anatomical group, group force curves,
upper/lower-body metabolic power, vertical contact force, and the seed's Figure 5: the
skier at four phases of the cycle with every muscle element coloured by activation).

:func:`write_comparison` writes ``comparison.csv`` (units in the headers),
``comparison.json`` and ``comparison.html`` for several styles (and muscle models):
the metrics table, bar charts of efficiency, impulse and metabolic work, the
efficiency-vs-performance scatter ("is the faster style the efficient one?", seed
section 5.2) and the 3 x 4 Figure 5 grid (one row per style, as on the seed's cover).

Every figure is also written as a PNG next to the HTML, and embedded in it as base64,
so the HTML file is portable on its own. Figures are rendered with matplotlib's Agg
canvas on :class:`matplotlib.figure.Figure` objects: pyplot is never used, so no
global figure or backend state changes. All files are written atomically.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .analysis import LOAD_SHARING_GROUPS, group_curves, metabolic_power, poling_phase
from .io import jsonable as _jsonable
from .io import write_atomic, write_atomic_bytes

if TYPE_CHECKING:  # pragma: no cover
    from .model import SkierModel
    from .simulate import Result

JOINT_ANGLES = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r", "flex_extension",
                "shoulder_elv_r", "elbow_flexion_r", "pole_angle_r")
"""Sagittal coordinates plotted in the joint-angle figure (whichever the trial has)."""

PHASES = (("pole plant", 0.1), ("peak pole force", 0.3), ("end of poling", 0.6),
          ("return", 0.9))
"""The four columns of the seed's Figure 5: label and nominal time [s] after the start."""

INACTIVE = 0.01
"""Activation below which a muscle element is drawn light grey in the skier figure."""

GROUP_FORCES = tuple(LOAD_SHARING_GROUPS)
"""Groups of the seed's sections 5.3-5.4 plotted in the group-force figure."""

STYLE_COLOURS = {"straight_leg": "#1f77b4", "heel_lift": "#d62728", "knee_bend": "#2ca02c"}
MODEL_MARKERS = ("o", "s", "^", "D", "v")
GREY = "#cfcfcf"
DPI = 100
GRID_DPI = 110
G = 9.81

_UNITS = (("_Ns", "N*s", "N·s"), ("_Nm", "N*m", "N·m"), ("_ms", "ms", "ms"),
          ("_kg", "kg", "kg"), ("_Hz", "Hz", "Hz"), ("_J", "J", "J"), ("_W", "W", "W"),
          ("_N", "N", "N"), ("_s", "s", "s"), ("_m", "m", "m"))
_SPECIAL_UNITS = {"efficiency": ("-", "-"), "failed_frames": ("frames", "frames"),
                  "worst_residual": ("N*m", "N·m"), "n_elements": ("-", "-"),
                  "peak_activation": ("-", "-")}


# --------------------------------------------------------------------------- units


def split_unit(key: str) -> tuple[str, str, str]:
    """``"impulse_Ns"`` -> ``("impulse", "N*s", "N·s")``: name, ASCII unit, display unit.

    Keys without a unit suffix are dimensionless (``"-"``) unless listed as special.
    """
    if key in _SPECIAL_UNITS:
        a, d = _SPECIAL_UNITS[key]
        return key, a, d
    for suffix, ascii_unit, disp in _UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], ascii_unit, disp
    return key, "-", "-"


def csv_header(key: str, text: bool = False) -> str:
    """CSV column header of a row key: ``"skiing_work [J]"``; text columns unchanged."""
    if text:
        return key
    name, unit, _ = split_unit(key)
    return f"{name} [{unit}]"


# --------------------------------------------------------------------------- figures


@dataclass
class _Png:
    """One rendered figure: file name, title, caption and the PNG bytes."""

    filename: str
    title: str
    caption: str
    png: bytes


def _new_figure(width: float, height: float):
    """A pyplot-free figure on an Agg canvas (no global matplotlib state touched)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _render(fig, dpi: int = DPI) -> bytes:
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi, facecolor="white",
                    metadata={"Software": None})
    finally:
        fig.clear()
    return buf.getvalue()


_RC = {"font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
       "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.grid": True, "grid.alpha": 0.3,
       "axes.spines.top": False, "axes.spines.right": False}


def _rc():
    import matplotlib

    return matplotlib.rc_context(_RC)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Contiguous True runs of a boolean array as (first, last) index pairs."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.diff(m.astype(int))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def _axial(result: Result) -> np.ndarray:
    pf = result.trial.pole_force
    return np.zeros((len(result.time), 2)) if pf is None else np.asarray(pf, float)


def _ok(result: Result) -> np.ndarray:
    return np.array([s in ("optimal", "inaccurate") for s in result.status], bool)


def _lower(result: Result) -> np.ndarray:
    n = result.activation.shape[1]
    return np.zeros(n, bool) if result.lower_body is None else np.asarray(result.lower_body, bool)


def _shade(ax, t: np.ndarray, planted: np.ndarray, ok: np.ndarray, legend: bool = False):
    """Poling phase (light blue) and failed frames (light red) behind a time series."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    for i, (a, b) in enumerate(_runs(planted)):
        ax.axvspan(t[a], t[b], color="#1f77b4", alpha=0.07, lw=0,
                   label="poling phase" if legend and i == 0 else None)
    for i, (a, b) in enumerate(_runs(~ok)):
        ax.axvspan(t[a] - dt / 2, t[b] + dt / 2, color="#d62728", alpha=0.18, lw=0,
                   label="failed frames" if legend and i == 0 else None)


def plot_pole_forces(result: Result) -> _Png:
    t = result.time
    axial = _axial(result)
    ok = _ok(result)
    planted = np.column_stack([poling_phase(axial[:, s]) for s in range(2)])
    fx = np.where(ok[:, None], result.pole_force_world[:, :, 0], np.nan)
    impulse = result.metrics.get("impulse_Ns", float("nan"))
    with _rc():
        fig = _new_figure(8.0, 5.2)
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        for s, (side, c) in enumerate((("right", "#1f77b4"), ("left", "#ff7f0e"))):
            ax1.plot(t, axial[:, s], color=c, lw=1.6, ls="-" if s == 0 else "--",
                     label=f"axial, {side} pole")
            ax2.plot(t, fx[:, s], color=c, lw=1.6, ls="-" if s == 0 else "--",
                     label=f"horizontal (x), {side} pole")
            ax2.fill_between(t, 0.0, np.nan_to_num(fx[:, s]), where=planted[:, s],
                             color=c, alpha=0.25, lw=0,
                             label="impulse (poling phase)" if s == 0 else None)
        _shade(ax1, t, planted.any(axis=1), ok, legend=True)
        _shade(ax2, t, planted.any(axis=1), ok)
        ax1.set_ylabel("axial pole force [N]")
        ax1.set_title("Pole forces (axial, from the trial)")
        ax1.legend(loc="upper right")
        ax2.axhline(0.0, color="k", lw=0.6)
        ax2.set_ylabel("horizontal force on tip [N]")
        ax2.set_xlabel("time [s]")
        ax2.set_title(f"Horizontal world component; shaded: propulsive impulse "
                      f"= {_fmt(impulse)} N·s")
        ax2.legend(loc="upper right")
        png = _render(fig)
    return _Png("report_pole_forces.png", "Pole forces",
                "Axial pole force of both poles (top) and the horizontal world component "
                "of the ground's force on the tips (bottom); the shaded area over the "
                "poling phase (axial force above the plant threshold) is the horizontal "
                "impulse (performance).", png)


def plot_joint_angles(result: Result) -> _Png:
    t = result.time
    names = result.trial.joint_names
    q = result.trial.q[:, 7:]
    sel = [n for n in JOINT_ANGLES if n in names]
    groups = ([n for n in sel if n in JOINT_ANGLES[:4]], [n for n in sel if n in JOINT_ANGLES[4:]])
    ok = _ok(result)
    planted = poling_phase(_axial(result)).any(axis=1)
    with _rc():
        fig = _new_figure(8.0, 5.2)
        axes = fig.subplots(2, 1, sharex=True)
        for ax, cols, title in zip(axes, groups, ("Legs and trunk", "Arm and pole (right)"),
                                   strict=True):
            for n in cols:
                ax.plot(t, np.degrees(q[:, names.index(n)]), lw=1.6, label=n)
            _shade(ax, t, planted, ok)
            ax.set_ylabel("angle [deg]")
            ax.set_title(title)
            if cols:
                ax.legend(loc="best", ncol=2)
            else:
                ax.text(0.5, 0.5, "no such coordinates in this trial", ha="center",
                        transform=ax.transAxes)
        axes[1].set_xlabel("time [s]")
        png = _render(fig)
    return _Png("report_joint_angles.png", "Joint angles",
                "Selected sagittal joint angles of the trial (degrees); shaded: poling "
                "phase.", png)


def group_activation(result: Result) -> tuple[list[str], np.ndarray]:
    """Max activation within each anatomical group per frame, groups sorted by peak.

    Returns the group names (highest peak first) and a (groups, frames) array (NaN in
    failed frames).
    """
    groups = np.array(result.muscle_groups)
    names = sorted(set(result.muscle_groups))
    act = np.asarray(result.activation, float)
    ok = _ok(result)
    mat = np.full((len(names), len(result.time)), np.nan)
    for i, g in enumerate(names):
        sub = act[:, groups == g]
        mat[i, ok] = np.max(np.nan_to_num(sub[ok]), axis=1) if ok.any() else np.nan
    peak = np.max(np.nan_to_num(mat, nan=-1.0), axis=1)
    order = np.argsort(-peak, kind="stable")
    return [names[i] for i in order], mat[order]


def plot_activation_map(result: Result) -> _Png:
    import matplotlib

    names, mat = group_activation(result)
    t = result.time
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    with _rc(), matplotlib.rc_context({"axes.grid": False}):
        fig = _new_figure(8.0, max(3.0, 0.13 * len(names) + 1.3))
        ax = fig.subplots()
        cmap = matplotlib.colormaps["YlOrRd"].with_extremes(bad="#9e9e9e")
        im = ax.imshow(np.ma.masked_invalid(mat), aspect="auto", cmap=cmap, vmin=0.0, vmax=1.0,
                       interpolation="nearest",
                       extent=(t[0] - dt / 2, t[-1] + dt / 2, len(names) - 0.5, -0.5))
        ax.set_yticks(np.arange(len(names)), names, fontsize=6)
        ax.set_xlabel("time [s]")
        ax.set_title("Activation by anatomical group (max over the group's elements), "
                     "sorted by peak")
        fig.colorbar(im, ax=ax, label="activation [-]", shrink=0.5, pad=0.01)
        png = _render(fig)
    return _Png("report_activation_map.png", "Activation map",
                f"Maximum activation within each of the {len(names)} anatomical groups over "
                "time, groups sorted by their peak (top: highest). Grey: failed frames.", png)


def plot_group_forces(result: Result) -> _Png:
    t = result.time
    present = [g for g in GROUP_FORCES if g in set(result.muscle_groups)]
    curves = group_curves(result, present) if present else {}
    ok = _ok(result)
    lower = _lower(result)
    lower_sum = np.nan_to_num(result.muscle_force[:, lower]).sum(axis=1)
    planted = poling_phase(_axial(result)).any(axis=1)
    with _rc():
        fig = _new_figure(10.0, 4.0)
        ax1, ax2 = fig.subplots(1, 2, width_ratios=(1.6, 1.0))
        for g in present:
            ax1.plot(t, np.where(ok, curves[g], np.nan), lw=1.6, label=g)
        _shade(ax1, t, planted, ok)
        ax1.set_title("Upper-body groups (summed element forces)")
        ax1.set_ylabel("muscle force [N]")
        ax1.set_xlabel("time [s]")
        if present:
            ax1.legend(loc="upper right")
        ax2.plot(t, np.where(ok, lower_sum, np.nan), color="#6a3d9a", lw=1.6,
                 label=f"lower body ({int(lower.sum())} elements)")
        _shade(ax2, t, planted, ok)
        ax2.set_title("Lower body (sum)")
        ax2.set_ylabel("muscle force [N]")
        ax2.set_xlabel("time [s]")
        ax2.legend(loc="upper right")
        png = _render(fig)
    return _Png("report_group_forces.png", "Group forces",
                "Summed muscle force of the groups studied in the seed's sections 5.3-5.4 "
                "(teres major, latissimus dorsi, the three triceps heads, pectoralis major) "
                "and of all lower-body elements.", png)


def plot_metabolic_power(result: Result) -> _Png:
    t = result.time
    ok = _ok(result)
    lower = _lower(result)
    p = metabolic_power(np.nan_to_num(result.muscle_force), np.nan_to_num(result.fibre_speed))
    up = np.where(ok, p[:, ~lower].sum(axis=1), np.nan)
    lo = np.where(ok, p[:, lower].sum(axis=1), np.nan)
    m = result.metrics
    planted = poling_phase(_axial(result)).any(axis=1)
    with _rc():
        fig = _new_figure(8.0, 3.6)
        ax = fig.subplots()
        ax.plot(t, up + lo, color="k", lw=1.2, ls=":", label="total "
                f"({_fmt(m.get('metabolic_work_J'))} J)")
        ax.plot(t, up, color="#1f77b4", lw=1.6,
                label=f"upper body ({_fmt(m.get('metabolic_work_upper_J'))} J)")
        ax.plot(t, lo, color="#6a3d9a", lw=1.6,
                label=f"lower body ({_fmt(m.get('metabolic_work_lower_J'))} J)")
        _shade(ax, t, planted, ok)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("metabolic power [W]")
        ax.set_title("Metabolic muscle power (legend: work over the cycle)")
        ax.legend(loc="upper right")
        png = _render(fig)
    return _Png("report_metabolic_power.png", "Metabolic power",
                "Metabolic muscle power summed over the upper- and lower-body elements "
                "(P = -F_m dL_ce/dt, divided by 0.25 when concentric and by -1.2 when "
                "eccentric).", png)


def plot_contact_forces(result: Result) -> _Png:
    t = result.time
    ok = _ok(result)
    cf = np.asarray(result.contact_force, float)
    names = list(result.contact_names)
    planted = poling_phase(_axial(result)).any(axis=1)
    mass = result.model_summary.get("total_mass_kg")
    with _rc():
        fig = _new_figure(8.0, 3.6)
        ax = fig.subplots()
        if cf.ndim == 3 and cf.shape[1]:
            fz = cf[:, :, 2]
            ax.plot(t, np.where(ok, np.nansum(fz, axis=1), np.nan), color="k", lw=1.8,
                    label="both feet")
            for side, c in (("_r", "#1f77b4"), ("_l", "#ff7f0e")):
                sel = [i for i, n in enumerate(names) if n.endswith(side)]
                if sel:
                    ax.plot(t, np.where(ok, np.nansum(fz[:, sel], axis=1), np.nan), color=c,
                            lw=1.2, ls="--", label=f"{'right' if side == '_r' else 'left'} foot")
        else:
            ax.text(0.5, 0.5, "no contact points in this simulation", ha="center",
                    transform=ax.transAxes)
        if mass:
            ax.axhline(mass * G, color="0.4", lw=0.8, ls=":", label=f"body weight {mass:.1f} kg")
        _shade(ax, t, planted, ok)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("vertical ground force [N]")
        ax.set_title("Foot contact force (vertical sum over contact points)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right")
        png = _render(fig)
    return _Png("report_contact_forces.png", "Contact forces",
                "Vertical ground reaction summed over the foot contact points.", png)


# --------------------------------------------------------------------------- Figure 5

_CHAINS = (
    # (side, frame chain): world polylines through frame origins
    ("c", ("pelvis", "lumbar5", "lumbar4", "lumbar3", "lumbar2", "lumbar1", "torso")),
    ("{s}", ("pelvis", "femur_{s}", "tibia_{s}", "talus_{s}")),
    ("{s}", ("clavicle_{s}", "humerus_{s}", "ulna_{s}", "lunate_{s}", "thirdmc_{s}")),
)
_HEAD_OFFSET = np.array([0.02, 0.10, 0.0])  # head-frame centre of the head circle [m]
_HEAD_RADIUS = 0.10
_TOE_TIP = np.array([0.05, 0.0, 0.0])  # toes-frame tip of the foot [m]


@dataclass
class _Pose:
    """Projected (x, z) geometry of the skier at one frame."""

    bones: dict[str, list[np.ndarray]]   # side "r" / "l" / "c" -> polylines (k, 2)
    poles: dict[str, np.ndarray]         # side -> (2, 2) grip, tip
    head: tuple[np.ndarray, float] | None
    muscles: list[np.ndarray]            # per element (k, 2)
    muscle_y: np.ndarray                 # mean world y per element (depth)
    centre_x: float                      # pelvis x

    def bounds(self) -> tuple[float, float, float, float]:
        pts = [p for v in self.bones.values() for p in v] + list(self.poles.values()) \
            + self.muscles
        allp = np.concatenate(pts) - [self.centre_x, 0.0]
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        if self.head is not None:
            c, r = self.head
            hi = np.maximum(hi, c - [self.centre_x, 0.0] + r)
        return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def _frame_exists(model: SkierModel, name: str) -> bool:
    return bool(model.model.existFrame(name))


def pose_geometry(model: SkierModel, q: np.ndarray, data: Any = None) -> _Pose:
    """Stick figure, poles and muscle polylines of independent configuration ``q``.

    Uses ``couplings.expand_q``, ``pinocchio.framesForwardKinematics`` and
    ``paths.compute(..., jacobian=False)``; projects world (x, z) (x forward, z up).
    ``data`` defaults to a fresh ``model.model.createData()`` (the solver's workspace
    is left alone).
    """
    import pinocchio as pin

    pm = model.model
    data = pm.createData() if data is None else data
    qf = model.couplings.expand_q(np.asarray(q, float))
    pin.framesForwardKinematics(pm, data, qf)

    def pos(name: str, local: np.ndarray | None = None) -> np.ndarray:
        m = data.oMf[pm.getFrameId(name)]
        p = m.translation if local is None else m.rotation @ local + m.translation
        return np.asarray(p)[[0, 2]]

    bones: dict[str, list[np.ndarray]] = {"r": [], "l": [], "c": []}
    for side_t, chain in _CHAINS:
        for s in (("r", "l") if side_t == "{s}" else ("c",)):
            names = [n.format(s=s) for n in chain]
            names = [n for n in names if _frame_exists(model, n)]
            if len(names) >= 2:
                bones[s].append(np.array([pos(n) for n in names]))
    # neck and head
    head = None
    if _frame_exists(model, "head"):
        top = [n for n in ("torso",) if _frame_exists(model, n)]
        hm = data.oMf[pm.getFrameId("head")]
        centre = (hm.rotation @ _HEAD_OFFSET + hm.translation)[[0, 2]]
        if top:
            bones["c"].append(np.array([pos(top[0]), pos("head")]))
        head = (centre, _HEAD_RADIUS)
    # feet: ankle -> heel -> forefoot -> toe tip, from the contact points where known
    contacts = model.document.get("contacts", [])
    for s in ("r", "l"):
        calcn, toes, talus = f"calcn_{s}", f"toes_{s}", f"talus_{s}"
        if not (_frame_exists(model, calcn) and _frame_exists(model, talus)):
            continue
        heel = [np.asarray(c["pos"], float) for c in contacts
                if c.get("body") == calcn and c.get("kind") == "heel"]
        fore = [np.asarray(c["pos"], float) for c in contacts
                if c.get("body") == calcn and c.get("kind") == "forefoot"]
        foot = [pos(talus), pos(calcn, np.mean(heel, axis=0)) if heel else pos(calcn)]
        if fore:
            foot.append(pos(calcn, np.mean(fore, axis=0)))
        if _frame_exists(model, toes):
            foot.append(pos(toes, _TOE_TIP))
        bones[s].append(np.array(foot))
    poles = {}
    for s in ("r", "l"):
        if _frame_exists(model, f"pole_{s}") and _frame_exists(model, f"pole_tip_{s}"):
            poles[s] = np.array([pos(f"pole_{s}"), pos(f"pole_tip_{s}")])
    st = model.paths.compute(data, qf, None, jacobian=False, kinematics_done=True)
    pts = np.asarray(st.points)
    owner = np.asarray(st.point_muscle)
    order = np.argsort(owner, kind="stable")
    pts, owner = pts[order], owner[order]
    cuts = np.flatnonzero(np.diff(owner)) + 1
    ids = owner[np.concatenate([[0], cuts])] if len(owner) else np.zeros(0, int)
    pieces = np.split(pts, cuts) if len(owner) else []
    n = model.n_muscles
    muscles: list[np.ndarray] = [np.zeros((0, 2))] * n
    depth = np.zeros(n)
    for m, piece in zip(ids, pieces, strict=True):
        muscles[m] = piece[:, [0, 2]]
        depth[m] = piece[:, 1].mean()
    centre = pos("pelvis")[0] if _frame_exists(model, "pelvis") else float(qf[0])
    return _Pose(bones, poles, head, muscles, depth, float(centre))


def draw_skier(ax, model: SkierModel, q: np.ndarray, activation: np.ndarray | None,
               pose: _Pose | None = None, cmap: Any = None, data: Any = None) -> int:
    """Draw the skier at ``q`` on ``ax`` (sagittal x-z view); returns the muscle count.

    Every muscle element is one polyline through its world path points, coloured by
    ``activation`` (0..1; below :data:`INACTIVE` or NaN: light grey). Bones are a stick
    figure through joint/frame origins (right side black, left side grey); the poles
    run from the grip frame ``pole_*`` to ``pole_tip_*``.

    Returns:
        The number of muscle polylines drawn (one per element with >= 2 points).
    """
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle

    pose = pose if pose is not None else pose_geometry(model, q, data)
    cmap = cmap if cmap is not None else _activation_cmap()
    n = len(pose.muscles)
    a = np.full(n, np.nan) if activation is None else np.asarray(activation, float)
    drawable = np.array([len(p) >= 2 for p in pose.muscles], bool)
    active = drawable & np.isfinite(a) & (a >= INACTIVE)
    idle = drawable & ~active
    # far (left) side first, then inactive muscles, near side, then active muscles
    for s, colour, z in (("l", "#8c8c8c", 1), ("r", "#1a1a1a", 3)):
        for line in pose.bones.get(s, []):
            ax.plot(line[:, 0], line[:, 1], color=colour, lw=2.2, zorder=z,
                    solid_capstyle="round")
        if s in pose.poles:
            p = pose.poles[s]
            ax.plot(p[:, 0], p[:, 1], color="#2b4a8b" if s == "r" else "#8ea3c9", lw=1.8,
                    zorder=z)
    for line in pose.bones.get("c", []):
        ax.plot(line[:, 0], line[:, 1], color="#1a1a1a", lw=2.6, zorder=3,
                solid_capstyle="round")
    if pose.head is not None:
        c, r = pose.head
        ax.add_patch(Circle(tuple(c), r, fill=False, ec="#1a1a1a", lw=1.6, zorder=3))
    ia = np.flatnonzero(idle)
    ia = ia[np.argsort(-pose.muscle_y[ia], kind="stable")]
    ax.add_collection(LineCollection([pose.muscles[i] for i in ia], colors=GREY,
                                     linewidths=0.5, zorder=2))
    aa = np.flatnonzero(active)
    aa = aa[np.argsort(a[aa], kind="stable")]
    vals = np.clip(a[aa], 0.0, 1.0)
    ax.add_collection(LineCollection([pose.muscles[i] for i in aa], colors=cmap(vals),
                                     linewidths=0.6 + 1.6 * vals, zorder=4))
    return int(len(ia) + len(aa))


def _activation_cmap():
    import matplotlib
    from matplotlib.colors import LinearSegmentedColormap

    base = matplotlib.colormaps["YlOrRd"]
    return LinearSegmentedColormap.from_list("activation", base(np.linspace(0.25, 1.0, 256)))


def phase_frames(result: Result) -> list[tuple[str, int]]:
    """The frames of the four Figure-5 phases: (label, frame index).

    Pole plant is the first frame with a planted pole, peak pole force the maximum of
    the summed axial force, end of poling the last planted frame of that poling phase,
    and the return phase the frame nearest 0.9 s after the start (or the last frame
    if that is not after the end of poling). Without pole forces, the frames nearest
    the nominal times of :data:`PHASES`.
    """
    t = np.asarray(result.time, float) - float(result.time[0])

    def nearest(x: float) -> int:
        return int(np.argmin(np.abs(t - x)))

    nominal = [nearest(x) for _, x in PHASES]
    axial = _axial(result)
    planted = poling_phase(axial).any(axis=1)
    if planted.any():
        total = axial.sum(axis=1)
        peak = int(np.argmax(np.where(planted, total, -np.inf)))
        run = next((a, b) for a, b in _runs(planted) if a <= peak <= b)
        frames = [int(run[0]), peak, int(run[1])]
        ret = nominal[3] if nominal[3] > frames[2] else len(t) - 1
        frames.append(int(ret))
    else:
        frames = nominal
    return [(label, k) for (label, _), k in zip(PHASES, frames, strict=True)]


def draw_phase_grid(fig, rows: list[tuple[str, Result]], model: SkierModel) -> np.ndarray:
    """The seed's Figure 5 on ``fig``: one row per (label, result), four phase columns.

    Returns the number of muscle polylines drawn per panel, shape (rows, 4).
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    cmap = _activation_cmap()
    data = model.model.createData()
    poses = []
    for _, res in rows:
        if res.activation.shape[1] != model.n_muscles:
            raise ValueError(f"result has {res.activation.shape[1]} muscle elements, the "
                             f"model {model.n_muscles}")
        poses.append([(label, k, pose_geometry(model, res.trial.q[k], data))
                      for label, k in phase_frames(res)])
    b = np.array([p.bounds() for row in poses for _, _, p in row])
    xlo, xhi = b[:, 0].min() - 0.05, b[:, 1].max() + 0.05
    zlo, zhi = min(b[:, 2].min(), 0.0) - 0.05, b[:, 3].max() + 0.05
    axes = np.atleast_2d(fig.subplots(len(rows), 4, squeeze=False))
    counts = np.zeros((len(rows), 4), int)
    for i, ((row_label, res), row) in enumerate(zip(rows, poses, strict=True)):
        ok = _ok(res)
        for j, (label, k, pose) in enumerate(row):
            ax = axes[i, j]
            act = res.activation[k] if ok[k] else None
            counts[i, j] = draw_skier(ax, model, res.trial.q[k], act, pose=pose, cmap=cmap)
            ax.axhline(0.0, color="#7f6a4f", lw=1.0, zorder=0)
            ax.set_xlim(pose.centre_x + xlo, pose.centre_x + xhi)
            ax.set_ylim(zlo, zhi)
            ax.set_aspect("equal")
            ax.grid(False)
            ax.set_xticks([])
            ax.set_yticks([])
            for sp in ax.spines.values():
                sp.set_visible(False)
            dt = float(res.time[k] - res.time[0])
            note = "" if ok[k] else " (failed frame)"
            ax.set_title(f"{label}, t = {dt:.2f} s{note}", fontsize=9)
            if j == 0:
                ax.set_ylabel(row_label, fontsize=10)
                ax.yaxis.label.set_visible(True)
    sm = ScalarMappable(Normalize(0.0, 1.0), cmap)
    fig.colorbar(sm, ax=axes.ravel().tolist(), shrink=0.6, pad=0.01,
                 label=f"activation [-] (grey: below {INACTIVE:g})")
    return counts


def plot_phase_grid(rows: list[tuple[str, Result]], model: SkierModel,
                    filename: str, title: str) -> tuple[_Png, np.ndarray]:
    with _rc():
        fig = _new_figure(13.5, 3.3 * len(rows) + 0.6)
        counts = draw_phase_grid(fig, rows, model)
        fig.suptitle(title, fontsize=11)
        png = _render(fig, dpi=GRID_DPI)
    cap = ("The skier at pole plant, peak pole force, end of poling and in the return "
           "phase (sagittal view, x forward). Bones: stick figure through joint centres "
           "(right side black, left grey); poles blue; every muscle element is a line "
           "through its path points coloured by its activation (grey: inactive).")
    return _Png(filename, title, cap, png), counts


# --------------------------------------------------------------------------- HTML

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:24px;
max-width:1400px;color:#222}
h1{margin-bottom:4px} h2{border-bottom:1px solid #ddd;padding-bottom:3px;margin-top:28px}
table{border-collapse:collapse;margin:8px 0;font-size:13px}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;vertical-align:top}
th{background:#f2f2f2} td.num{text-align:right;font-variant-numeric:tabular-nums}
.banner{background:#b00020;color:#fff;font-weight:bold;font-size:18px;padding:10px 14px;
margin:10px 0;border-radius:4px}
.ok{color:#1b7f2a}.bad{color:#b00020;font-weight:bold}
figure{margin:16px 0} figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:13px;color:#555;max-width:1000px}
code{background:#f6f6f6;padding:0 3px}
"""


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "–"
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if not math.isfinite(x):
            return "nan"
        return f"{x:.{digits}g}"
    return str(x)


def _kv_table(d: dict[str, Any]) -> str:
    rows = []
    for k, v in d.items():
        if isinstance(v, (dict, list, tuple)):
            val = f"<code>{_e(json.dumps(_jsonable(v)))}</code>"
            cls = ""
        else:
            val = _e(_fmt(v, 6))
            cls = ' class="num"' if isinstance(v, (int, float, np.number)) \
                and not isinstance(v, bool) else ""
        rows.append(f"<tr><th><code>{_e(k)}</code></th><td{cls}>{val}</td></tr>")
    return "<table>" + "".join(rows) + "</table>"


def _metrics_table(metrics: dict[str, Any]) -> str:
    rows = ["<tr><th>metric</th><th>value</th><th>unit</th></tr>"]
    for k, v in metrics.items():
        if isinstance(v, dict):
            continue
        _, _, unit = split_unit(k)
        val = _fmt(v)
        if k == "efficiency" and isinstance(v, (float, int)) and math.isfinite(v):
            val += f" ({100 * v:.2f} %)"
        rows.append(f'<tr><th><code>{_e(k)}</code></th><td class="num">{_e(val)}</td>'
                    f"<td>{_e(unit)}</td></tr>")
    out = "<table>" + "".join(rows) + "</table>"
    for k, v in metrics.items():
        if isinstance(v, dict):
            out += f"<h3><code>{_e(k)}</code></h3>" + _nested_table(v)
    return out


def _nested_table(d: dict[str, Any]) -> str:
    """A dict of dicts (e.g. load_sharing) as a table: rows = outer keys."""
    cols: list[str] = []
    for v in d.values():
        for c in (v if isinstance(v, dict) else {}):
            if c not in cols:
                cols.append(c)
    head = "<tr><th>group</th>" + "".join(
        f"<th><code>{_e(c)}</code><br>[{_e(split_unit(c)[2])}]</th>" for c in cols) + "</tr>"
    body = []
    for g, v in d.items():
        v = v if isinstance(v, dict) else {"value": v}
        body.append(f"<tr><th><code>{_e(g)}</code></th>" + "".join(
            f'<td class="num">{_e(_fmt(v.get(c)))}</td>' for c in cols) + "</tr>")
    return "<table>" + head + "".join(body) + "</table>"


def _figure_html(f: _Png) -> str:
    b64 = base64.b64encode(f.png).decode("ascii")
    return (f'<figure id="{_e(f.filename)}"><img alt="{_e(f.title)}" '
            f'src="data:image/png;base64,{b64}"><figcaption><b>{_e(f.title)}.</b> '
            f"{_e(f.caption)} <i>({_e(f.filename)})</i></figcaption></figure>")


def _page(title: str, body: str) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>\n{body}\n"
            "</body></html>\n")


_BANNER = ('<div class="banner">SYNTHETIC DATA &mdash; {what}: generated motion and pole '
           "forces, not measured data. Numbers illustrate the method only.</div>")


def _failed_html(result: Result, limit: int = 50) -> str:
    failed = result.failed
    wr = result.worst_residual
    out = (f"<p>Worst residual over solved frames: <b>{_e(_fmt(wr))}</b> N·m / N. "
           f"Failed frames: <b class=\"{'bad' if failed else 'ok'}\">{len(failed)}</b> of "
           f"{len(result.status)}.</p>")
    if failed:
        rows = ["<tr><th>frame</th><th>time [s]</th><th>status</th><th>message</th></tr>"]
        for k in failed[:limit]:
            rows.append(f'<tr><td class="num">{k}</td><td class="num">{result.time[k]:.4f}</td>'
                        f"<td>{_e(result.status[k])}</td>"
                        f"<td>{_e(result.messages.get(k, ''))}</td></tr>")
        out += "<table>" + "".join(rows) + "</table>"
        if len(failed) > limit:
            out += f"<p>... and {len(failed) - limit} more (see frames.csv).</p>"
    return out


def report_figures(result: Result, model: SkierModel) -> list[_Png]:
    """All figures of one trial's report (rendered PNGs)."""
    figs = [plot_pole_forces(result), plot_joint_angles(result), plot_activation_map(result),
            plot_group_forces(result), plot_metabolic_power(result),
            plot_contact_forces(result)]
    fig5, _ = plot_phase_grid([(result.trial.name, result)], model, "report_figure5.png",
                              f"Figure 5: {result.trial.name}")
    return [fig5] + figs


def write_report(result: Result, out_dir: str | Path, model: SkierModel | None = None) -> Path:
    """Write ``report.html`` (figures embedded) and the figure PNGs into ``out_dir``.

    Args:
        result: a simulated trial (:func:`skier_pin.simulate.simulate`).
        out_dir: output folder (created if needed).
        model: the model that produced ``result`` (needed for the skier figure); by
            default loaded from the files named in ``result.model_summary``.

    Returns:
        The path of ``report.html``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = model if model is not None else _model_for(result, {})
    if model is None:
        raise ValueError("write_report needs the model (its files named in "
                         "result.model_summary were not found)")
    figs = report_figures(result, model)
    for f in figs:
        write_atomic_bytes(out / f.filename, f.png)
    tr = result.trial
    t = result.time
    parts = [f"<h1>Double-poling simulation: {_e(tr.name)}</h1>"]
    if tr.synthetic:
        parts.append(_BANNER.format(what=_e(tr.name)))
    parts.append(
        f"<p>{len(t)} frames, {t[-1] - t[0]:.3f} s at {_fmt(tr.rate_hz)} Hz; "
        f"muscle model <code>{_e(result.settings.get('muscle_model', '?'))}</code>, "
        f"criterion <code>{_e(result.settings.get('criterion', '?'))}</code>.</p>")
    if tr.metadata:
        parts.append("<h2>Trial</h2>" + _kv_table(tr.metadata))
    parts.append("<h2>Metrics</h2>" + _metrics_table(result.metrics))
    parts.append("<h2>Solution quality</h2>" + _failed_html(result))
    parts.append("<h2>Figures</h2>" + "".join(_figure_html(f) for f in figs))
    parts.append("<h2>Model</h2>" + _kv_table(result.model_summary))
    parts.append("<h2>Settings</h2>" + _kv_table(result.settings))
    return write_atomic(out / "report.html", _page(f"skier-pin report: {tr.name}",
                                                   "\n".join(parts)))


# --------------------------------------------------------------------------- comparison

COMPARISON_COLUMNS = (
    ("skiing_work_J", "skiing work"), ("metabolic_work_J", "metabolic work"),
    ("metabolic_work_upper_J", "metabolic work, upper body"),
    ("metabolic_work_lower_J", "metabolic work, lower body"), ("efficiency", "efficiency"),
    ("impulse_Ns", "impulse"), ("peak_pole_force_N", "peak pole force"),
)


def _flatten(row: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in row.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _is_text(v: Any) -> bool:
    return isinstance(v, str)


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def _row_key(row: dict[str, Any]) -> str:
    return f"{row.get('style')}_{row.get('muscle_model')}"


def _row_value(row: dict[str, Any], key: str, result: Result | None) -> Any:
    if key in row:
        return row[key]
    if result is not None:
        return result.metrics.get(key)
    return None


def _model_for(result: Result, cache: dict) -> SkierModel | None:
    """The model named in ``result.model_summary`` (cached), or None if not found."""
    from .model import load_skier

    urdf = result.model_summary.get("urdf")
    mus = result.model_summary.get("muscles_file")
    key = (urdf, mus)
    if key not in cache:
        try:
            cache[key] = load_skier(urdf, mus) if urdf else load_skier()
        except Exception:  # any missing or invalid file: the figure is skipped
            cache[key] = None
    return cache[key]


def _as_float(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def plot_comparison_bars(rows: list[dict[str, Any]], results: dict[str, Result]) -> _Png:
    styles = list(dict.fromkeys(r.get("style") for r in rows))
    mms = list(dict.fromkeys(r.get("muscle_model") for r in rows))
    lookup = {(r.get("style"), r.get("muscle_model")): r for r in rows}

    def val(s, mm, key):
        r = lookup.get((s, mm))
        return float("nan") if r is None else _as_float(_row_value(r, key, results.get(
            _row_key(r))))

    x = np.arange(len(styles))
    w = 0.8 / max(len(mms), 1)
    with _rc():
        fig = _new_figure(13.0, 4.2)
        axes = fig.subplots(1, 3)
        for k, mm in enumerate(mms):
            off = (k - (len(mms) - 1) / 2) * w
            hatch = (None, "//", "..", "xx")[k % 4]
            eff = [val(s, mm, "efficiency") * 100 for s in styles]
            imp = [val(s, mm, "impulse_Ns") for s in styles]
            up = np.array([val(s, mm, "metabolic_work_upper_J") for s in styles])
            lo = np.array([val(s, mm, "metabolic_work_lower_J") for s in styles])
            cols = [STYLE_COLOURS.get(s, f"C{i}") for i, s in enumerate(styles)]
            axes[0].bar(x + off, eff, w, color=cols, hatch=hatch, ec="k", lw=0.5,
                        label=f"{mm}")
            axes[1].bar(x + off, imp, w, color=cols, hatch=hatch, ec="k", lw=0.5,
                        label=f"{mm}")
            axes[2].bar(x + off, up, w, color="#1f77b4", hatch=hatch, ec="k", lw=0.5)
            axes[2].bar(x + off, lo, w, bottom=np.nan_to_num(up), color="#6a3d9a",
                        hatch=hatch, ec="k", lw=0.5)
            for ax, vals in ((axes[0], eff), (axes[1], imp)):
                for xi, v in zip(x + off, vals, strict=True):
                    if math.isfinite(v):
                        ax.annotate(f"{v:.3g}", (xi, v), ha="center", va="bottom",
                                    fontsize=7, xytext=(0, 2), textcoords="offset points")
        for ax, title, ylabel in (
                (axes[0], "Skiing efficiency", "efficiency [%]"),
                (axes[1], "Performance: horizontal pole impulse", "impulse [N·s]"),
                (axes[2], "Metabolic muscle work", "metabolic work [J]")):
            ax.set_xticks(x, [str(s) for s in styles])
            ax.margins(y=0.15)
            ax.set_title(title)
            ax.set_ylabel(ylabel)
            ax.grid(axis="x", visible=False)
        if len(mms) > 1:
            axes[0].legend(title="muscle model")
        from matplotlib.patches import Patch

        axes[2].margins(y=0.3)
        axes[2].legend(handles=[Patch(color="#1f77b4", label="upper body"),
                                Patch(color="#6a3d9a", label="lower body")],
                       loc="upper left", ncol=2)
        png = _render(fig)
    return _Png("comparison_bars.png", "Efficiency, impulse and metabolic work per style",
                "Skiing efficiency (skiing work / metabolic work), horizontal pole impulse "
                "(performance) and metabolic work split into upper and lower body"
                + (" (hatching: muscle model)." if len(mms) > 1 else "."), png)


def plot_tradeoff(rows: list[dict[str, Any]], results: dict[str, Result]) -> _Png:
    mms = list(dict.fromkeys(r.get("muscle_model") for r in rows))
    with _rc():
        fig = _new_figure(6.5, 5.0)
        ax = fig.subplots()
        for i, r in enumerate(rows):
            res = results.get(_row_key(r))
            e = _as_float(_row_value(r, "efficiency", res)) * 100
            imp = _as_float(_row_value(r, "impulse_Ns", res))
            s, mm = r.get("style"), r.get("muscle_model")
            ax.scatter([e], [imp], s=80, color=STYLE_COLOURS.get(s, f"C{i}"),
                       marker=MODEL_MARKERS[mms.index(mm) % len(MODEL_MARKERS)], ec="k",
                       zorder=3, label=f"{s} ({mm})" if len(mms) > 1 else str(s))
            if math.isfinite(e) and math.isfinite(imp):
                ax.annotate(str(s), (e, imp), xytext=(6, 4), textcoords="offset points",
                            fontsize=8)
        ax.set_xlabel("skiing efficiency [%]  (skiing work / metabolic work)")
        ax.set_ylabel("performance: horizontal impulse [N·s]")
        ax.set_title("Is the faster style the efficient one?")
        ax.legend(loc="best")
        ax.margins(0.2)
        png = _render(fig)
    return _Png("comparison_tradeoff.png", "Efficiency vs performance",
                "One point per style: efficiency (x) against the horizontal pole impulse "
                "(y). Up and to the right would be both faster and more efficient (seed "
                "section 5.2: efficiency and performance need not go together).", png)


def write_comparison(rows: list[dict[str, Any]], results: dict[str, Result],
                     out_dir: str | Path, model: SkierModel | None = None) -> dict[str, Path]:
    """Write ``comparison.csv``, ``comparison.json`` and ``comparison.html``.

    Args:
        rows: one dict per (style, muscle model): ``style``, ``muscle_model``, ``elbow``
            and the scalar metrics (keys with unit suffixes, as in ``Result.metrics``).
        results: ``"<style>_<muscle_model>"`` -> :class:`~skier_pin.simulate.Result`.
        out_dir: output folder (created if needed).
        model: the model of the results, for the Figure 5 grid; by default loaded from
            the files named in each result's ``model_summary``.

    Returns:
        File name -> path of everything written (the three files and the PNGs).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    flat = [_flatten(r) for r in rows]
    synthetic = {k: bool(r.trial.synthetic) for k, r in results.items()}
    for f, r in zip(flat, rows, strict=True):
        if _row_key(r) in synthetic and "synthetic" not in f:
            f["synthetic"] = synthetic[_row_key(r)]
    any_synth = any(synthetic.values())
    keys: list[str] = []
    for f in flat:
        for k in f:
            if k not in keys:
                keys.append(k)
    text = {k: all(_is_text(f[k]) or isinstance(f[k], (bool, np.bool_)) or f[k] is None
                   for f in flat if k in f) for k in keys}
    files: dict[str, Path] = {}
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    if any_synth:
        buf.write("# synthetic: generated motion, not measured data\n")
    w.writerow([csv_header(k, text[k]) for k in keys])
    for f in flat:
        w.writerow([_csv_value(f.get(k)) for k in keys])
    files["comparison.csv"] = write_atomic(out / "comparison.csv", buf.getvalue())
    doc = {
        "synthetic": any_synth,
        "units": {k: (None if text[k] else split_unit(k)[1]) for k in keys},
        "rows": flat,
        "results": {k: {"trial": r.trial.name, "synthetic": bool(r.trial.synthetic),
                        "n_frames": len(r.time), "failed_frames": r.failed,
                        "worst_residual": r.worst_residual, "settings": r.settings,
                        "metrics": r.metrics} for k, r in results.items()},
    }
    files["comparison.json"] = write_atomic(
        out / "comparison.json", json.dumps(_jsonable(doc), indent=1, default=str) + "\n")

    figs = [plot_tradeoff(rows, results), plot_comparison_bars(rows, results)]
    notes = []
    cache: dict = {}
    mms = list(dict.fromkeys(r.get("muscle_model") for r in rows))
    for mm in mms:
        grid = [(str(r.get("style")), results[_row_key(r)]) for r in rows
                if r.get("muscle_model") == mm and _row_key(r) in results]
        if not grid:
            continue
        m = model if model is not None else _model_for(grid[0][1], cache)
        if m is None:
            notes.append(f"Figure 5 ({mm}) not drawn: the model files named in the results "
                         "were not found.")
            continue
        png, _ = plot_phase_grid(grid, m, f"comparison_figure5_{mm}.png",
                                 f"Figure 5: styles with the {mm} muscle model")
        figs.append(png)
    for f in figs:
        files[f.filename] = write_atomic_bytes(out / f.filename, f.png)

    parts = ["<h1>Double-poling styles compared</h1>"]
    if any_synth:
        names = ", ".join(k for k, s in synthetic.items() if s)
        parts.append(_BANNER.format(what=_e(names)))
    head = ["style", "muscle model"] + (["elbow"] if any("elbow" in r for r in rows) else [])
    cells = "".join(f"<th>{_e(h)}</th>" for h in head) + "".join(
        f"<th>{_e(label)}<br><code>{_e(k)}</code> [{_e(split_unit(k)[2])}]</th>"
        for k, label in COMPARISON_COLUMNS)
    trs = [f"<tr>{cells}<th>failed frames</th><th>worst residual<br>[N·m]</th></tr>"]
    for r in rows:
        res = results.get(_row_key(r))
        tds = [r.get("style"), r.get("muscle_model")] + ([r.get("elbow")] if "elbow" in head
                                                        else [])
        row = "".join(f"<td>{_e(_fmt(v))}</td>" for v in tds)
        row += "".join(f'<td class="num">{_e(_fmt(_row_value(r, k, res)))}</td>'
                       for k, _ in COMPARISON_COLUMNS)
        nf = _row_value(r, "failed_frames", res)
        wr = r.get("worst_residual", res.worst_residual if res is not None else None)
        row += f'<td class="num">{_e(_fmt(nf))}</td><td class="num">{_e(_fmt(wr))}</td>'
        trs.append(f"<tr>{row}</tr>")
    parts.append("<h2>Metrics</h2><table>" + "".join(trs) + "</table>")
    parts.append("<p>Also written: <code>comparison.csv</code> (units in the headers) and "
                 "<code>comparison.json</code>.</p>")
    parts.extend(f"<p class=\"bad\">{_e(n)}</p>" for n in notes)
    parts.append("<h2>Figures</h2>" + "".join(_figure_html(f) for f in figs))
    files["comparison.html"] = write_atomic(out / "comparison.html",
                                            _page("skier-pin: styles compared",
                                                  "\n".join(parts)))
    return files
