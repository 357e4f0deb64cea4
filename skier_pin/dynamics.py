"""Inverse dynamics in independent coordinates, with poles and foot contact.

For one frame (seed eq. 13-16, DESIGN step 4):

    tau = G^T ( RNEA(q, v, a) - sum_k J_k^T F_k )          (known part, [N·m] / [N])

with ``F_k`` the known external point forces (world frame) at named frames (the pole
tips). The unknowns must produce ``tau``:

    R F_t  +  B lambda  =  tau

with ``R = -dL/dq`` the moment arms and ``F_t`` the tendon forces, and ``B lambda`` the
foot-ground reaction:

* ``contact="points"`` (default): unilateral point contacts at heel and forefoot of
  each foot (medial and lateral, see the muscle file's ``contacts``) with a linearized
  (pyramidal) friction cone: ``f = sum_e beta_e (n + mu t_e)``, ``beta_e >= 0``, four edges
  per point; ``B = G^T J_c^T [n + mu t_e]``. Contacts can be switched off per frame
  (heel lifted).
* ``contact="weld"``: each foot welded to the ground with a free six-component wrench
  at the calcaneus origin (world-aligned).
* ``contact=None``: no ground.

Driven coordinates (the hand-to-pole hinges by default) get a free, zero-cost driver
reaction: the seed's motion drivers that carry whatever no muscle crosses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .errors import UnknownNameError
from .model import SkierModel

MAIN_JOINTS = {
    "hip_r": "hip_flexion_r", "hip_l": "hip_flexion_l",
    "knee_r": "knee_angle_r_translation2", "knee_l": "knee_angle_l_translation2",
    "ankle_r": "ankle_angle_r", "ankle_l": "ankle_angle_l",
    "L5_S1": "flex_extension",
    "shoulder_r": "elv_angle_r", "shoulder_l": "elv_angle_l",
    "elbow_r": "elbow_flexion_r", "elbow_l": "elbow_flexion_l",
}
"""Joint reactions reported: name -> first Pinocchio joint of the distal segment."""


@dataclass(frozen=True)
class ContactSpec:
    """How the feet meet the ground.

    Attributes:
        kind: "points", "weld" or None.
        mu: friction coefficient of the linearized cone.
        normal: ground normal in the world (unit).
    """

    kind: str | None = "points"
    mu: float = 0.8
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)


class FrameEquations(NamedTuple):
    """Equations of one frame in independent coordinates.

    ``R F_t + B lam = tau``; rows follow ``model.coordinate_names``.
    """

    tau: np.ndarray
    B: np.ndarray
    free_lower: np.ndarray
    free_upper: np.ndarray


class InverseDynamics:
    """Inverse dynamics of a :class:`SkierModel` with contacts and external forces.

    Args:
        model: the skier.
        contact: :class:`ContactSpec` (default heel/forefoot points, mu = 0.8).
        driven: coordinates with a free driver reaction (default the pole hinges).
    """

    def __init__(self, model: SkierModel, contact: ContactSpec | None = None,
                 driven: tuple[str, ...] | None = None) -> None:
        self.skier = model
        self.contact = contact or ContactSpec()
        pm = model.model
        self.points = list(model.document.get("contacts", []))
        self.point_names = [p["name"] for p in self.points]
        # contact points as Pinocchio frames (added once, at load time)
        self.point_frames = []
        for p in self.points:
            fname = f"contact_{p['name']}"
            if not pm.existFrame(fname):
                body = model.frame_id(p["body"])
                fr = pm.frames[body]
                placement = fr.placement * pin.SE3(np.eye(3), np.asarray(p["pos"], float))
                pm.addFrame(pin.Frame(fname, fr.parentJoint, body, placement,
                                      pin.FrameType.OP_FRAME))
            self.point_frames.append(pm.getFrameId(fname))
        self.weld_frames = [model.frame_id(f"calcn_{s}") for s in ("r", "l")
                            if self.contact.kind == "weld"]
        model.data = pm.createData()
        model._frame_ids = {f.name: k for k, f in enumerate(pm.frames)}
        self.data = model.data
        n = np.asarray(self.contact.normal, float)
        n = n / np.linalg.norm(n)
        t1 = np.cross(n, [0.0, 1.0, 0.0] if abs(n[1]) < 0.9 else [1.0, 0.0, 0.0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        mu = self.contact.mu
        self.generators = np.array([n + mu * t1, n - mu * t1, n + mu * t2, n - mu * t2]).T
        if driven is None:
            driven = tuple(c for c in model.coordinate_names if c.startswith("pole_angle_"))
        self.driven = list(driven)
        self.driven_idx = [model.coordinate_index(c) for c in self.driven]
        self.free_names = self._free_names()
        self.reaction_joints = {k: pm.getJointId(j) for k, j in MAIN_JOINTS.items()
                                if pm.existJointName(j)}

    def _free_names(self) -> list[str]:
        names = []
        if self.contact.kind == "points":
            names += [f"{p}_edge{e}" for p in self.point_names for e in range(4)]
        elif self.contact.kind == "weld":
            names += [f"weld_{s}_{c}" for s in ("r", "l")
                      for c in ("fx", "fy", "fz", "mx", "my", "mz")]
        names += [f"driver_{c}" for c in self.driven]
        return names

    @property
    def n_free(self) -> int:
        return len(self.free_names)

    def frame_jacobian(self, name: str) -> np.ndarray:
        """6 x nv_full Jacobian (world-aligned) of a frame; kinematics must be current."""
        return pin.getFrameJacobian(self.skier.model, self.data, self.skier.frame_id(name),
                                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    def equations(self, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                  forces: dict[str, np.ndarray] | None = None,
                  active: np.ndarray | None = None, kinematics_done: bool = False,
                  g: object | None = None) -> FrameEquations:
        """``tau`` and the contact matrix at one frame.

        Args:
            q, v, a: independent configuration, velocity, acceleration.
            forces: frame name -> world force [N] applied at the frame's origin.
            active: per contact point, whether it may carry load (default all).
            kinematics_done: ``computeJointJacobians`` already ran at this q.
            g: the coupling Jacobian at q if the caller has it.
        """
        sk = self.skier
        cp = sk.couplings
        qf, vf, af = cp.expand_q(q), cp.expand_v(q, v), cp.expand_a(q, v, a)
        pm, data = sk.model, self.data
        if not kinematics_done:
            pin.computeJointJacobians(pm, data, qf)
        tau_full = pin.rnea(pm, data, qf, vf, af).copy()
        for fname, f in (forces or {}).items():
            if fname not in sk._frame_ids:
                raise UnknownNameError("frame", fname, list(sk._frame_ids))
            j = self.frame_jacobian(fname)[:3]
            tau_full -= j.T @ np.asarray(f, float)
        gm = cp.jacobian(q) if g is None else g
        tau = gm.T @ tau_full
        cols = []
        lo, hi = [], []
        if self.contact.kind == "points":
            act = np.ones(len(self.points), bool) if active is None else np.asarray(active, bool)
            for k, fid in enumerate(self.point_frames):
                jc = pin.getFrameJacobian(pm, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                cols.append(jc[:3].T @ self.generators)
                lo += [0.0] * 4
                hi += [np.inf if act[k] else 0.0] * 4
        elif self.contact.kind == "weld":
            for fid in self.weld_frames:
                cols.append(pin.getFrameJacobian(pm, data, fid,
                                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).T)
                lo += [-np.inf] * 6
                hi += [np.inf] * 6
        b_full = np.concatenate(cols, axis=1) if cols else np.zeros((pm.nv, 0))
        b = np.asarray(gm.T @ b_full)
        if self.driven_idx:
            d = np.zeros((cp.nv, len(self.driven_idx)))
            d[self.driven_idx, np.arange(len(self.driven_idx))] = 1.0
            b = np.concatenate([b, d], axis=1)
            lo += [-np.inf] * len(self.driven_idx)
            hi += [np.inf] * len(self.driven_idx)
        return FrameEquations(np.asarray(tau).ravel(), b, np.array(lo), np.array(hi))

    def contact_forces(self, free: np.ndarray) -> np.ndarray:
        """World contact forces per point (n_points, 3) from the cone coefficients."""
        if self.contact.kind != "points":
            return np.zeros((0, 3))
        beta = np.asarray(free[: 4 * len(self.points)]).reshape(-1, 4)
        return beta @ self.generators.T

    def ground_wrench_world(self, free: np.ndarray) -> np.ndarray:
        """Total ground force [N] (3,) on the skier."""
        if self.contact.kind == "points":
            return self.contact_forces(free).sum(axis=0)
        if self.contact.kind == "weld":
            w = np.asarray(free[:12]).reshape(2, 6)
            return w[:, :3].sum(axis=0)
        return np.zeros(3)

    def joint_reactions(self, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                        tendon_force: np.ndarray, free: np.ndarray,
                        forces: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """Reaction force [N] (world frame) transmitted into each main joint's distal side.

        Muscle tensions are applied to the bodies along their paths (force
        ``-F_t c_i`` at each path point, see :mod:`skier_pin.paths`), contact, driver and
        external forces likewise; RNEA then gives the spatial force that the proximal
        segment exerts on the distal subtree through the joint.
        """
        sk = self.skier
        pm, data = sk.model, self.data
        cp = sk.couplings
        qf, vf, af = cp.expand_q(q), cp.expand_v(q, v), cp.expand_a(q, v, a)
        pin.computeJointJacobians(pm, data, qf)
        pin.updateFramePlacements(pm, data)
        st = sk.paths.compute(data, qf, None, jacobian=False, kinematics_done=True)
        pts = st.points
        f_pts = -tendon_force[st.point_muscle][:, None] * st.point_coef
        joint_of_point = st.point_joint
        fext = [pin.Force.Zero() for _ in range(pm.njoints)]
        wrench = np.zeros((pm.njoints, 6))
        np.add.at(wrench[:, :3], joint_of_point, f_pts)
        np.add.at(wrench[:, 3:], joint_of_point, np.cross(pts, f_pts))
        world_forces = dict(forces or {})
        if self.contact.kind == "points":
            for k, f in enumerate(self.contact_forces(free)):
                world_forces[pm.frames[self.point_frames[k]].name] = f
        for fname, f in world_forces.items():
            fid = pm.getFrameId(fname)
            jid = pm.frames[fid].parentJoint
            x = data.oMf[fid].translation
            wrench[jid, :3] += f
            wrench[jid, 3:] += np.cross(x, f)
        if self.contact.kind == "weld":
            w = np.asarray(free[:12]).reshape(2, 6)
            for k, fid in enumerate(self.weld_frames):
                jid = pm.frames[fid].parentJoint
                x = data.oMf[fid].translation
                wrench[jid, :3] += w[k, :3]
                wrench[jid, 3:] += w[k, 3:] + np.cross(x, w[k, :3])
        for jid in range(1, pm.njoints):
            if np.any(wrench[jid]):
                # world wrench about the origin -> joint-local frame
                f_world = pin.Force(wrench[jid, :3], wrench[jid, 3:])
                fext[jid] = data.oMi[jid].actInv(f_world)
        pin.rnea(pm, data, qf, vf, af, fext)
        out = {}
        for key, jid in self.reaction_joints.items():
            f_local = data.f[jid]
            out[key] = data.oMi[jid].rotation @ f_local.linear
        return out
