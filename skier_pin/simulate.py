"""The frame loop: from a trial to activations, forces and study outputs.

For every frame (DESIGN steps 1-7):

1. expand the independent q, v, a to Pinocchio's coordinates (couplings);
2. joint Jacobians and forward kinematics once (``computeJointJacobians``);
3. muscle paths: L, dL/dt, moment arms R = -dL/dq G;
4. inverse dynamics with the pole forces and the foot-contact matrix;
5. muscle model: F_t = F_max (f0 + H a) (constant or Hill);
6. recruitment: A a + B lam = b with A = R diag(F_max H), b = tau - R F_max f0, on a
   persistent, warm-started :class:`recruitment.Recruiter`;
7. outputs: activation, tendon and muscle forces, contraction speeds, contact forces,
   joint reactions, residual and status per frame.

A frame that cannot be solved is reported (``Result.failed``, ``Result.status``, the
reason in ``Result.messages``); its rows are NaN *and* flagged, never silently.
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

import recruitment as rc

from .dynamics import ContactSpec, InverseDynamics
from .errors import FrameFailure, SkierPinError, UnknownNameError
from .io import jsonable as _jsonable
from .io import write_atomic
from .model import SkierModel
from .muscles import MuscleParameters, get_muscle_model
from .trial import Trial

WEIGHTINGS = ("decomposition", "element")
SOLVED = ("optimal", "inaccurate")
EQUATION_TOLERANCE = 1e-6
"""Largest accepted equality residual [N·m] / [N] of a solved frame."""


class FrameProblem(NamedTuple):
    """One frame's recruitment inputs and the states they came from."""

    A: np.ndarray
    b: np.ndarray
    eq: Any
    path_state: Any
    muscle_state: Any
    forces: dict[str, Any]
    pole_world: np.ndarray
    tip_velocity: np.ndarray


@dataclass(frozen=True)
class Reserves:
    """Reserve actuators: one per named coordinate, strength [N·m] and penalty.

    A reserve's force is ``strength * r``; its cost is ``penalty * r^2`` in QP-type
    criteria and ``penalty * |r|`` in LP-type ones (see :mod:`recruitment`).
    """

    coordinates: tuple[str, ...]
    strength: float = 10.0
    penalty: float = 1e3
    fallback: bool = False
    """False: reserves are part of every frame's criterion (OpenSim's reserves).
    True: a frame is solved without them first and with them only if the muscles cannot
    carry it, so they never replace force the muscles can give."""


def study_reserves(model: SkierModel, strength: float = 1.0,
                   penalty: float = 1e3) -> Reserves:
    """Reserve actuators on every coordinate (root residuals included), a fallback.

    :class:`FrameSolver` solves each frame without them first; only a frame the muscles
    and contacts cannot carry is solved again with them, so they never replace muscle
    force the muscles can give. Kinematic data is never exactly consistent with
    unilateral foot contacts (a lifted heel leaves a support *line*), and a uniform
    athlete strength still leaves a few frames beyond the muscles' capacity; OpenSim's
    and AnyBody's answer is a heavily penalized reserve per coordinate. The study
    reports every use (``Result.reserve``, ``metrics["reserve_peak"]``,
    ``summary["reserve_frames"]``).
    """
    return Reserves(tuple(model.coordinate_names), strength=strength, penalty=penalty,
                    fallback=True)


STUDY_STRENGTH = 4.0
"""Athlete strength factor on F_max used by the double-poling study (see docs/MODEL.md).

MyoSuite's muscles are an average adult's (MoBL-ARMS, Christophy, Rajagopal); with
F_max x 1 the lumbar extensors carry only about a third of the flexion-extension
torque the generated cycles need at the end of poling, and the shoulder depressors are
at their limit. One uniform factor, the same for every style and muscle model."""


@dataclass
class Result:
    """Outputs of :func:`simulate` (rows: frames).

    Units: activation [-], forces [N], speeds [m/s], lengths [m], residual [N·m]/[N].
    """

    trial: Trial
    muscle_names: list[str]
    muscle_groups: list[str]
    coordinate_names: list[str]
    free_names: list[str]
    contact_names: list[str]
    time: np.ndarray
    activation: np.ndarray
    tendon_force: np.ndarray
    muscle_force: np.ndarray
    fibre_speed: np.ndarray
    length: np.ndarray
    speed: np.ndarray
    contact_force: np.ndarray
    free: np.ndarray
    pole_force_world: np.ndarray
    pole_tip_velocity: np.ndarray
    joint_reactions: dict[str, np.ndarray]
    residual: np.ndarray
    status: list[str]
    messages: dict[int, str]
    iterations: np.ndarray
    levels: np.ndarray
    solve_time: np.ndarray
    reserve_names: list[str] = field(default_factory=list)
    reserve: np.ndarray | None = None
    settings: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)
    lower_body: np.ndarray | None = None
    model_summary: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> list[int]:
        """Indices of frames that were not solved."""
        return [k for k, s in enumerate(self.status) if s not in SOLVED]

    @property
    def inaccurate(self) -> list[int]:
        """Frames whose equations hold but whose optimality was not confirmed."""
        return [k for k, s in enumerate(self.status) if s == "inaccurate"]

    @property
    def worst_residual(self) -> float:
        ok = [k for k in range(len(self.status)) if self.status[k] in SOLVED]
        return float(np.max(self.residual[ok])) if ok else float("nan")

    def summary(self) -> dict[str, Any]:
        return {
            "synthetic": bool(self.trial.synthetic),
            "trial": {"name": self.trial.name, "n_frames": int(len(self.time)),
                      "duration_s": float(self.time[-1] - self.time[0]),
                      "rate_hz": self.trial.rate_hz, "metadata": self.trial.metadata},
            "model": self.model_summary,
            "settings": self.settings,
            "metrics": self.metrics,
            "worst_residual": self.worst_residual,
            "failed_frames": [{"frame": k, "time_s": float(self.time[k]),
                               "status": self.status[k], "message": self.messages.get(k, "")}
                              for k in self.failed],
            "inaccurate_frames": self.inaccurate,
            "reserve_frames": [] if self.reserve is None else [
                int(k) for k in np.flatnonzero(np.nan_to_num(np.abs(self.reserve)).max(
                    axis=1, initial=0.0) > 0.0)],
            "solve_time_ms_median": float(np.median(self.solve_time) * 1e3),
            "minmax_levels_median": float(np.median(self.levels)),
        }

    def save(self, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
        """Write ``summary.json`` and per-frame CSV files (units in headers), atomically."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        t = self.time
        files = {}

        def table(name: str, columns: list[str], data: np.ndarray) -> None:
            buf = io.StringIO()
            w = csv.writer(buf, lineterminator="\n")
            if self.trial.synthetic:
                buf.write("# synthetic: generated motion, not measured data\n")
            w.writerow(["time [s]"] + columns)
            for k in range(len(t)):
                w.writerow([f"{t[k]:.6g}"] + [f"{x:.6g}" for x in data[k]])
            files[name] = write_atomic(out / name, buf.getvalue())

        table("activation.csv", [f"{n} [-]" for n in self.muscle_names], self.activation)
        table("tendon_force.csv", [f"{n} [N]" for n in self.muscle_names], self.tendon_force)
        table("muscle_force.csv", [f"{n} [N]" for n in self.muscle_names], self.muscle_force)
        table("fibre_speed.csv", [f"{n} [m/s]" for n in self.muscle_names], self.fibre_speed)
        cf = self.contact_force.reshape(len(t), -1)
        table("contact_force.csv", [f"{p}_{c} [N]" for p in self.contact_names
                                    for c in ("x", "y", "z")], cf)
        pf = self.pole_force_world.reshape(len(t), -1)
        table("pole_force.csv", [f"pole_tip_{s}_{c} [N]" for s in ("r", "l")
                                 for c in ("x", "y", "z")], pf)
        if self.joint_reactions:
            names = list(self.joint_reactions)
            jr = np.concatenate([self.joint_reactions[n] for n in names], axis=1)
            table("joint_reactions.csv", [f"{n}_{c} [N]" for n in names for c in ("x", "y", "z")],
                  jr)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["frame", "time [s]", "status", "residual [N*m]", "iterations",
                    "minmax_levels", "solve_time [ms]", "message"])
        for k in range(len(t)):
            w.writerow([k, f"{t[k]:.6g}", self.status[k], f"{self.residual[k]:.3e}",
                        int(self.iterations[k]), int(self.levels[k]),
                        f"{self.solve_time[k] * 1e3:.3f}", self.messages.get(k, "")])
        files["frames.csv"] = write_atomic(out / "frames.csv", buf.getvalue())
        files["summary.json"] = write_atomic(
            out / "summary.json", json.dumps(_jsonable(self.summary()), indent=1) + "\n")
        return files


def criterion_from_name(name: str, power: float = 2.0, aux: float = 1e-2) -> Any:
    """``minmax`` | ``minmax-aux`` | ``polynomial`` -> a recruitment criterion."""
    if name == "minmax":
        return rc.MinMax()
    if name in ("minmax-aux", "minmax_aux"):
        return rc.MinMax(aux=aux)
    if name == "polynomial":
        return rc.Polynomial(p=power)
    raise UnknownNameError("criterion", name, ["minmax", "minmax-aux", "polynomial"])


def _with_strength(muscles: list[dict[str, Any]],
                   strength: float | dict[str, float]) -> list[dict[str, Any]]:
    """Elements with F_max multiplied by an athlete strength factor.

    ``strength`` is one factor for every element or a map group -> factor (groups not
    named keep 1). It is a modelling assumption of the study, reported in the settings.
    """
    if isinstance(strength, (int, float)):
        if strength == 1.0:
            return muscles
        if not strength > 0:
            raise SkierPinError(f"strength factor must be > 0, got {strength!r}")
        return [{**m, "F_max": m["F_max"] * strength} for m in muscles]
    groups = {m["group"] for m in muscles}
    unknown = sorted(set(strength) - groups)
    if unknown:
        raise UnknownNameError("muscle group", unknown[0], sorted(groups))
    return [{**m, "F_max": m["F_max"] * strength.get(m["group"], 1.0)} for m in muscles]


def _criterion_power(criterion: Any) -> float:
    p = getattr(criterion, "p", None)
    return float("inf") if p is None else float(p)


class FrameSolver:
    """Everything that persists across frames: model workspaces, muscle model, solver.

    Build once per (model, settings), then call :meth:`solve_frame` for every frame.
    """

    def __init__(self, model: SkierModel, muscle_model: str = "hill", criterion: Any = None,
                 contact: ContactSpec | None = None, weighting: str = "decomposition",
                 reserves: Reserves | None = None, solver: str | None = None,
                 activation_min: float = 0.0, reactions: bool = True,
                 strength: float | dict[str, float] = 1.0) -> None:
        self.model = model
        self.criterion = criterion if criterion is not None else rc.MinMax()
        self.dyn = InverseDynamics(model, contact)
        self.strength = strength
        self.params = MuscleParameters.from_dicts(
            _with_strength(model.document["muscles"], strength))
        self.muscle_model_name = muscle_model
        self.muscles = get_muscle_model(muscle_model, self.params)
        if weighting not in WEIGHTINGS:
            raise UnknownNameError("weighting", weighting, WEIGHTINGS)
        self.weighting = weighting
        p = _criterion_power(self.criterion)
        if weighting == "decomposition":
            self.weights = rc.decomposition_weights(model.parameters.F_max, model.muscle_groups, p)
        else:
            self.weights = np.ones(model.n_muscles)
        self.activation_min = activation_min
        self.reserves = reserves
        nv = model.nv
        self.reserve_names: list[str] = []
        if reserves is not None:
            idx = [model.coordinate_index(c) for c in reserves.coordinates]
            self._reserve_cols = np.zeros((nv, len(idx)))
            self._reserve_cols[idx, np.arange(len(idx))] = reserves.strength
            self.reserve_names = [f"reserve_{c}" for c in reserves.coordinates]
        else:
            self._reserve_cols = np.zeros((nv, 0))
        self.free_names = self.dyn.free_names + self.reserve_names
        # Reserves are a fallback: a frame is first solved without them (so that the
        # criterion can never trade muscle activity for reserve force), and only a frame
        # the muscles cannot carry is solved again with them.
        self._always = bool(self.reserve_names) and not reserves.fallback
        n_first = len(self.free_names) if self._always else len(self.dyn.free_names)
        self.recruiter = rc.Recruiter(self.criterion, n=model.n_muscles, k=nv, m=n_first,
                                      solver=solver)
        self.recruiter_reserves = (
            rc.Recruiter(self.criterion, n=model.n_muscles, k=nv, m=len(self.free_names),
                         solver=solver) if self.reserve_names and not self._always else None)
        self.solver_name = solver
        self.reactions = reactions
        pm = model.model
        # models without poles (imported OpenSim models, ...) simply have no pole loads
        self.tip_frames = [model.frame_id(f"pole_tip_{s}") for s in ("r", "l")
                           if pm.existFrame(f"pole_tip_{s}")]
        self._pm = pm

    def solve_frame(self, trial: Trial, k: int) -> dict[str, Any]:
        """Solve frame ``k`` of ``trial``; raises FrameFailure with the reason.

        A frame that fails on warm solvers is tried once more on cold ones (the strict
        min/max levels are numerically delicate, and a stale warm start can derail them).
        """
        try:
            return self._solve_frame(trial, k)
        except FrameFailure:
            for rec in (self.recruiter, self.recruiter_reserves):
                if rec is not None:
                    rec.reset()
            return self._solve_frame(trial, k)

    def frame_problem(self, trial: Trial, k: int) -> FrameProblem:
        """Kinematics, geometry, muscle linearization and equations of frame ``k``.

        The recruitment problem is ``A a + eq.B lam = b`` (rows: coordinates, columns:
        elements); the benchmark harness times the solve on exactly these problems.
        """
        sk, pm, data = self.model, self._pm, self.dyn.data
        cp = sk.couplings
        q, v, a = trial.q[k], trial.v[k], trial.a[k]
        qf, vf = cp.expand_q(q), cp.expand_v(q, v)
        pin.computeJointJacobians(pm, data, qf)
        st = sk.paths.compute(data, qf, vf, kinematics_done=True)
        g = cp.jacobian(q)
        moment_arm = -np.asarray(st.dldq @ g)
        lin = self.muscles.linearize(st.length, st.speed)
        fmax = self.params.F_max
        pole_world = np.zeros((2, 3))
        forces: dict[str, Any] = {}
        for s, fid in enumerate(self.tip_frames):
            pin.updateFramePlacement(pm, data, fid)
            axis = data.oMf[fid].rotation[:, 0]
            axial = 0.0 if trial.pole_force is None else trial.pole_force[k, s]
            pole_world[s] = -axial * axis
            forces[pm.frames[fid].name] = pole_world[s]
        for frame, f in trial.external.items():
            forces[frame] = forces.get(frame, 0.0) + f[k]
        active = None if trial.contact_active is None else trial.contact_active[k]
        eq = self.dyn.equations(q, v, a, forces, active, kinematics_done=True, g=g)
        tip_vel = np.zeros((2, 3))
        for s, fid in enumerate(self.tip_frames):
            tip_vel[s] = pin.getFrameVelocity(pm, data, fid,
                                              pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
        # rows: coordinates; columns: elements (moment_arm is elements x coordinates)
        A = moment_arm.T * (fmax * lin.H)[None, :]
        b = eq.tau - moment_arm.T @ (fmax * lin.f0)
        return FrameProblem(A, b, eq, st, lin, forces, pole_world, tip_vel)

    def _solve_frame(self, trial: Trial, k: int) -> dict[str, Any]:
        sk = self.model
        q, v, a = trial.q[k], trial.v[k], trial.a[k]
        A, b, eq, st, lin, forces, pole_world, tip_vel = self.frame_problem(trial, k)
        fmax = self.params.F_max
        nres = self._reserve_cols.shape[1]
        with_reserves = {
            "B": np.concatenate([eq.B, self._reserve_cols], axis=1),
            "free_lower": np.concatenate([eq.free_lower, np.full(nres, -np.inf)]),
            "free_upper": np.concatenate([eq.free_upper, np.full(nres, np.inf)]),
            "free_cost": np.concatenate([np.zeros(len(eq.free_lower)),
                                         np.full(nres, self.reserves.penalty if nres else 0.0)]),
        }
        t0 = _time.perf_counter()
        lam_extra = None
        try:
            if self._always:
                B = with_reserves["B"]
                sol = self.recruiter.solve(A, b, lower=self.activation_min, upper=1.0,
                                           weights=self.weights, row_names=sk.coordinate_names,
                                           **with_reserves)
            else:
                sol = self.recruiter.solve(A, b, lower=self.activation_min, upper=1.0,
                                           weights=self.weights, B=eq.B,
                                           free_lower=eq.free_lower, free_upper=eq.free_upper,
                                           row_names=sk.coordinate_names)
                B = np.concatenate([eq.B, np.zeros_like(self._reserve_cols)], axis=1)
                lam_extra = np.zeros(nres)
        except rc.RecruitmentError as exc:
            if self.recruiter_reserves is None:
                raise FrameFailure(f"frame {k} (t = {trial.time[k]:.4f} s): {exc}") from exc
            B = with_reserves["B"]
            try:
                sol = self.recruiter_reserves.solve(
                    A, b, lower=self.activation_min, upper=1.0, weights=self.weights,
                    row_names=sk.coordinate_names, **with_reserves)
            except rc.RecruitmentError as exc2:
                raise FrameFailure(f"frame {k} (t = {trial.time[k]:.4f} s): {exc2}") from exc2
            lam_extra = None
        dt = _time.perf_counter() - t0
        act = np.asarray(sol.x)
        lam = np.asarray(sol.free) if lam_extra is None else np.concatenate(
            [np.asarray(sol.free), lam_extra])
        residual = float(np.max(np.abs(A @ act + B @ lam - b)))
        # "inaccurate": the equations hold but the solver's optimality (KKT to 1e-8) was
        # not confirmed; kept, flagged per frame, counted in the summary
        accepted = sol.status == "optimal" or (
            sol.status == "inaccurate" and residual <= EQUATION_TOLERANCE)
        if not accepted:
            raise FrameFailure(f"frame {k} (t = {trial.time[k]:.4f} s): solver status "
                               f"{sol.status}; {getattr(sol, 'message', '')}")
        tendon = fmax * (lin.f0 + lin.H * act)
        ev = self.muscles.evaluate(st.length, st.speed, act)
        out = {
            "activation": act, "tendon_force": tendon, "muscle_force": ev.F_m,
            "fibre_speed": ev.L_ce_dot, "length": st.length, "speed": st.speed,
            "contact": self.dyn.contact_forces(lam), "free": lam, "pole_world": pole_world,
            "tip_velocity": tip_vel, "residual": residual, "iterations": sol.iterations,
            "levels": len(getattr(sol, "levels", []) or []), "solve_time": dt,
            "reserve": lam[len(eq.free_lower):],
            "status": sol.status,
        }
        if self.reactions:
            out["reactions"] = self.dyn.joint_reactions(q, v, a, tendon, lam, forces)
        return out


def simulate(model: SkierModel, trial: Trial, muscle_model: str = "hill",
             criterion: Any = None, contact: ContactSpec | None = None,
             weighting: str = "decomposition", reserves: Reserves | None = None,
             solver: str | None = None, reactions: bool = True, progress: bool | None = None,
             raise_on_failure: bool = False, metrics: bool = True,
             solver_state: FrameSolver | None = None,
             strength: float | dict[str, float] = 1.0) -> Result:
    """Run every frame of ``trial`` and return a :class:`Result`.

    Args:
        model: the skier (or another model loaded with :func:`skier_pin.load_skier`).
        trial: motion and loads (:mod:`skier_pin.motion`).
        muscle_model: ``constant``, ``hill`` (elastic tendon, seed eqs. 17-29) or ``rigid``.
        criterion: a :mod:`recruitment` criterion (default strict ``MinMax()``).
        contact: foot-ground model (default heel/forefoot points, mu = 0.8).
        weighting: ``decomposition`` (seed 3.6, default) or ``element`` (all weights 1).
        reserves: optional reserve actuators.
        solver: recruitment backend name (default: proxsuite for QPs, HiGHS for LPs).
        reactions: compute joint reaction forces.
        progress: show a progress bar on stderr (default: when stderr is a terminal).
        raise_on_failure: raise FrameFailure at the first failed frame instead of
            recording it.
        metrics: compute the study metrics (:mod:`skier_pin.analysis`).
        solver_state: reuse a :class:`FrameSolver` (warm starts across trials).
        strength: athlete strength factor on F_max (one number or group -> factor).
    """
    if trial.joint_names != model.joint_names:
        missing = sorted(set(model.joint_names) - set(trial.joint_names))
        raise SkierPinError(f"trial {trial.name!r} was made for another model (joint columns "
                            f"differ; missing: {', '.join(missing[:10])})")
    fs = solver_state or FrameSolver(model, muscle_model, criterion, contact, weighting,
                                     reserves, solver, reactions=reactions, strength=strength)
    n, nm = trial.n_frames, model.n_muscles
    nan = np.full((n, nm), np.nan)
    res = {k: nan.copy() for k in ("activation", "tendon_force", "muscle_force",
                                   "fibre_speed", "length", "speed")}
    npts = len(fs.dyn.point_names)
    contact_f = np.full((n, npts, 3), np.nan)
    free = np.full((n, len(fs.free_names)), np.nan)
    pole_w = np.full((n, 2, 3), np.nan)
    tip_v = np.full((n, 2, 3), np.nan)
    residual = np.full(n, np.nan)
    iters = np.zeros(n, int)
    levels = np.zeros(n, int)
    stime = np.zeros(n)
    reactions_out: dict[str, np.ndarray] = {}
    status: list[str] = []
    messages: dict[int, str] = {}
    show = sys.stderr.isatty() if progress is None else progress
    t_start = _time.perf_counter()
    for k in range(n):
        try:
            out = fs.solve_frame(trial, k)
        except FrameFailure as exc:
            if raise_on_failure:
                raise
            status.append("failed")
            messages[k] = str(exc)
            continue
        status.append(out["status"])
        for key in res:
            res[key][k] = out[key]
        contact_f[k] = out["contact"] if npts else 0.0
        free[k] = out["free"]
        pole_w[k] = out["pole_world"]
        tip_v[k] = out["tip_velocity"]
        residual[k] = out["residual"]
        iters[k] = out["iterations"]
        levels[k] = out["levels"]
        stime[k] = out["solve_time"]
        for name, f in out.get("reactions", {}).items():
            reactions_out.setdefault(name, np.full((n, 3), np.nan))[k] = f
        if show:
            _progress(k + 1, n, t_start, trial.name)
    if show:
        sys.stderr.write("\n")
    reserve = None
    if fs.reserve_names:
        reserve = free[:, len(fs.dyn.free_names):] * fs.reserves.strength
    result = Result(
        trial=trial, muscle_names=model.muscle_names, muscle_groups=model.muscle_groups,
        coordinate_names=model.coordinate_names, free_names=fs.free_names,
        contact_names=fs.dyn.point_names, time=trial.time,
        activation=res["activation"], tendon_force=res["tendon_force"],
        muscle_force=res["muscle_force"], fibre_speed=res["fibre_speed"],
        length=res["length"], speed=res["speed"], contact_force=contact_f, free=free,
        pole_force_world=pole_w, pole_tip_velocity=tip_v, joint_reactions=reactions_out,
        residual=residual, status=status, messages=messages, iterations=iters, levels=levels,
        solve_time=stime, reserve_names=fs.reserve_names, reserve=reserve,
        lower_body=model.lower_body.copy(), model_summary=model.summary(),
        settings={
            "muscle_model": fs.muscle_model_name,
            "strength_factor": fs.strength,
            "criterion": repr(fs.criterion),
            "weighting": fs.weighting,
            "solver": fs.solver_name or "default (proxsuite QP / HiGHS LP)",
            "contact": {"kind": fs.dyn.contact.kind, "mu": fs.dyn.contact.mu},
            "driven_coordinates": fs.dyn.driven,
            "reserves": None if fs.reserves is None else {
                "coordinates": list(fs.reserves.coordinates),
                "strength": fs.reserves.strength, "penalty": fs.reserves.penalty},
            "wall_time_s": _time.perf_counter() - t_start,
        },
    )
    if metrics:
        from .analysis import study_metrics

        result.metrics = study_metrics(result)
    return result


def _progress(done: int, total: int, t0: float, label: str) -> None:
    width = 30
    frac = done / total
    elapsed = _time.perf_counter() - t0
    eta = elapsed / frac - elapsed if frac > 0 else 0.0
    bar = "#" * int(width * frac) + "-" * (width - int(width * frac))
    sys.stderr.write(f"\r{label[:30]:30s} [{bar}] {done}/{total} {elapsed:5.1f}s eta {eta:4.1f}s")
    sys.stderr.flush()
