"""Build small, valid hwpg trajectory files directly with h5py (layout: ``docs/hdf5.md``).

The tests of ``hwpg plot`` and ``hwpg simulate`` must not depend on ``hwpg plan``:
this module writes the layout itself, from the documentation, with its own
kinematics (pinocchio, a Newton leg IK) and its own finite differences.

Files it builds:

- :func:`build_talos` — Talos in half-sitting, the soles on the ground, the
  waist following a chosen path: ``"stand"`` (still), ``"sway"`` (a few
  centimetres to the left and back, balanced), ``"step"`` (a slow step of the
  right foot) or ``"push"`` (the waist, and the CoM with it, pushed far in front
  of the toes: infeasible, the robot falls).
- :func:`build_point_mass` — a cart-table (``hrp2-lipm``) walk of a few steps,
  with no ``/joints``.
- :func:`corrupt_copy`, :func:`truncated_copy`, :func:`foreign_file`,
  :func:`future_version_copy` — files readers must refuse.
"""

from __future__ import annotations

import datetime
import functools
import json
import shutil
from pathlib import Path

import h5py
import numpy as np

REPO = Path(__file__).resolve().parent.parent
G = 9.81


# --------------------------------------------------------------------------- writing


def _write(path: Path, root: dict, datasets: dict, group_attrs: dict) -> Path:
    """Write ``datasets`` (``name → (values, units, frame, extra attrs)``) as docs/hdf5.md says."""
    path = Path(path)
    time = datasets["time"][0]
    n = len(time)
    with h5py.File(path, "w", track_order=True) as f:
        f.attrs["format"] = "hwpg-trajectory"
        f.attrs["format_version"] = 1
        for k, v in root.items():
            f.attrs[k] = v
        t = f.create_dataset("time", data=time)
        t.attrs["units"], t.attrs["frame"] = "s", ""
        t.make_scale("time")
        for name, (values, units, frame, extra) in datasets.items():
            if name == "time":
                continue
            values = np.asarray(values)
            big = values.size > 256
            ds = f.create_dataset(name, data=values, compression="gzip" if big else None, shuffle=big)
            ds.attrs["units"], ds.attrs["frame"] = units, frame
            for k, v in extra.items():
                ds.attrs[k] = v
            if values.ndim >= 1 and values.shape[0] == n:
                ds.dims[0].attach_scale(t)
        for group, attrs in group_attrs.items():
            g = f.require_group(group)
            for k, v in attrs.items():
                g.attrs[k] = v
    return path


def _root_attrs(robot: str, robot_file: str, model: str, multibody: bool, T: float, zc: float,
                script_name: str, stages: int, algorithm: str) -> dict:
    return {
        "hwpg_version": "0.1.0",
        "robot": robot,
        "robot_file": robot_file,
        "robot_model": model,
        "multibody": multibody,
        "script": f"# built by tests/trajectory_builder.py\n:samplingperiod {T}\n:comheight {zc:.4f}\n",
        "script_name": script_name,
        "parameters": json.dumps({"samplingperiod": T, "comheight": zc}),
        "control_period": T,
        "com_height": zc,
        "gravity": G,
        "zmp_algorithm": algorithm,
        "stages": stages,
        "zmp_frame": "world",
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }


def _yaw_quat(yaw: np.ndarray) -> np.ndarray:
    """Quaternions x, y, z, w of rotations about z."""
    yaw = np.asarray(yaw, float)
    z = np.zeros_like(yaw)
    return np.stack([z, z, np.sin(yaw / 2), np.cos(yaw / 2)], axis=-1)


def _target_waist(zmp: np.ndarray, waist: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    d = np.column_stack([zmp[:, 0] - waist[:, 0], zmp[:, 1] - waist[:, 1], -waist[:, 2]])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]])


def _footstep_sets(pos, yaw, side, t_land, t_liftoff, sole) -> tuple[dict, dict]:
    ds = {
        "footsteps/position": (np.asarray(pos, float), "m", "world", {}),
        "footsteps/yaw": (np.asarray(yaw, float), "rad", "world", {}),
        "footsteps/side": (np.asarray(side, np.int8), "", "", {}),
        "footsteps/t_land": (np.asarray(t_land, float), "s", "", {}),
        "footsteps/t_liftoff": (np.asarray(t_liftoff, float), "s", "", {}),
    }
    attrs = {"footsteps": {"sole_xmin": sole[0], "sole_xmax": sole[1], "sole_ymin": sole[2], "sole_ymax": sole[3]}}
    return ds, attrs


def _smoothstep(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10 - 15 * s + 6 * s * s)  # quintic, zero velocity and acceleration at both ends


# --------------------------------------------------------------------------- Talos


@functools.cache
def talos():
    """(model, half_sitting q with the soles on z = 0, robot file text, model string)."""
    import pinocchio as pin

    from hwpg_cli.robot.model_files import example_robot_data_version, model_file

    text = (REPO / "robots" / "talos.toml").read_text(encoding="utf-8")
    urdf = "talos_data/robots/talos_reduced.urdf"
    model = pin.buildModelFromUrdf(str(model_file(urdf)), pin.JointModelFreeFlyer())
    pin.loadReferenceConfigurations(model, str(model_file("talos_data/srdf/talos.srdf")))
    q0 = np.array(model.referenceConfigurations["half_sitting"])
    data = model.createData()
    q0[:3] = 0.0
    pin.framesForwardKinematics(model, data, q0)
    z_sole = data.oMf[model.getFrameId("left_sole_link")].translation[2]
    q0[2] = -z_sole  # world origin below the waist, soles on the ground
    return model, q0, text, f"{urdf} (example-robot-data {example_robot_data_version()})"


def _leg_ik(model, data, q: np.ndarray, frame_id: int, target, v_idx: np.ndarray, q_idx: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    for _ in range(30):
        pin.framesForwardKinematics(model, data, q)
        err = pin.log6(data.oMf[frame_id].actInv(target)).vector
        if np.linalg.norm(err) < 1e-11:
            break
        J = pin.computeFrameJacobian(model, data, q, frame_id, pin.LOCAL)[:, v_idx]
        q[q_idx] += np.linalg.solve(J, err)
    else:
        raise RuntimeError("leg IK did not converge (waist path out of reach)")
    return q


def build_talos(path: str | Path, motion: str = "stand", duration: float = 2.0, T: float = 0.005,
                amplitude: float | None = None, stages: int = 2) -> Path:
    """Talos standing on both feet while the waist follows ``motion``.

    Args:
        path: file to write.
        motion: ``"stand"``, ``"sway"`` (waist y → +amplitude → 0, default 0.04 m),
            ``"step"`` (a quasi-static step of the right foot, amplitude forward,
            default 0.05 m: waist over the left foot, lift 4 cm, land, waist back) or
            ``"push"`` (waist x → +amplitude in 0.6 s then held, default 0.30 m: the CoM
            ends far in front of the toes).
        duration: length of the plan [s].
        T: control period [s].
        stages: 2 writes ``/zmp/multibody_stage1`` (the final ZMP plus a 5 mm
            synthetic ripple, for drawing), 1 writes none.
    """
    import pinocchio as pin

    model, q0, robot_text, model_str = talos()
    data = model.createData()
    n = int(round(duration / T))
    time = (np.arange(n) + 1) * T
    feet = {side: model.getFrameId(f"{side}_sole_link") for side in ("left", "right")}
    pin.framesForwardKinematics(model, data, q0)
    targets = {side: data.oMf[fid].copy() for side, fid in feet.items()}
    legs = {side: [f"leg_{side}_{i}_joint" for i in range(1, 7)] for side in ("left", "right")}
    idx = {side: (np.array([model.joints[model.getJointId(j)].idx_v for j in js]),
                  np.array([model.joints[model.getJointId(j)].idx_q for j in js])) for side, js in legs.items()}

    waist = np.tile(q0[:3], (n, 1))
    foot_path = {side: np.tile(targets[side].translation, (n, 1)) for side in ("left", "right")}
    contact = {side: np.ones(n, bool) for side in ("left", "right")}
    steps = []  # (side, position, t_land) of the landings
    if motion == "step":
        # quasi-static step of the right foot: waist over the left foot, lift, step, waist back
        a = 0.05 if amplitude is None else amplitude  # step length [m]
        d = duration
        shift = 0.95 * targets["left"].translation[1]
        waist[:, 1] += shift * (_smoothstep((time - 0.1 * d) / (0.3 * d)) - _smoothstep((time - 0.65 * d) / (0.3 * d)))
        waist[:, 0] += 0.5 * a * _smoothstep((time - 0.65 * d) / (0.3 * d))
        t_up, t_down = 0.42 * d, 0.62 * d
        s = (time - t_up) / (t_down - t_up)
        swing = (s > 0) & (s < 1)
        foot_path["right"][:, 0] += a * _smoothstep(s)
        foot_path["right"][swing, 2] += 0.04 * np.sin(np.pi * s[swing]) ** 2
        contact["right"][swing] = False
        steps.append(("right", foot_path["right"][-1].copy(), float(time[np.flatnonzero(swing)[-1] + 1])))
        t_liftoff_right = float(time[np.flatnonzero(swing)[0]])
    elif motion == "sway":
        a = 0.04 if amplitude is None else amplitude
        waist[:, 1] += a * np.sin(np.pi * np.clip((time - 0.2) / (duration - 0.4), 0, 1)) ** 2
    elif motion == "push":
        a = 0.30 if amplitude is None else amplitude
        waist[:, 0] += a * _smoothstep((time - 0.2) / 0.6)
        waist[:, 2] -= 0.10 * _smoothstep((time - 0.2) / 0.6)  # bend to keep the feet reachable
    elif motion != "stand":
        raise ValueError(f"unknown motion {motion!r}")

    q = np.tile(q0, (n, 1))
    qk = q0.copy()
    for k in range(n):
        qk[:3] = waist[k]
        for side in ("left", "right"):
            target = pin.SE3(targets[side].rotation, foot_path[side][k])
            qk = _leg_ik(model, data, qk, feet[side], target, *idx[side])
        q[k] = qk

    # consistent finite differences on the configuration Lie group (central inside)
    v = np.zeros((n, model.nv))
    for k in range(n):
        lo, hi = max(k - 1, 0), min(k + 1, n - 1)
        if hi > lo:
            v[k] = pin.difference(model, q[lo], q[hi]) / ((hi - lo) * T)
    a_ = np.gradient(v, T, axis=0) if n > 2 else np.zeros_like(v)

    com = np.zeros((n, 3))
    zmp_mb = np.zeros((n, 2))
    mass = sum(i.mass for i in model.inertias)
    for k in range(n):
        pin.computeCentroidalMomentumTimeVariation(model, data, q[k], v[k], a_[k])
        c = data.com[0].copy()
        f = data.dhg.linear + mass * G * np.array([0, 0, 1.0])
        moment = np.cross(c, f) + data.dhg.angular
        com[k] = c
        zmp_mb[k] = (-moment[1] / f[2], moment[0] / f[2])
    com_v = np.gradient(com, T, axis=0)
    com_a = np.gradient(com_v, T, axis=0)
    zc = float(com[0, 2])
    zmp_ref = com[:, :2] - zc / G * com_a[:, :2]
    yaw = np.zeros(n)

    ds = {
        "time": (time, "s", "", {}),
        "com/position": (com, "m", "world", {}),
        "com/velocity": (com_v, "m/s", "world", {}),
        "com/acceleration": (com_a, "m/s^2", "world", {}),
        "com/position_stage1": (com, "m", "world", {}),
        "com/yaw": (yaw, "rad", "world", {}),
        "com/multibody": (com, "m", "world", {}),
        "zmp/reference": (zmp_ref, "m", "world", {}),
        "zmp/multibody": (zmp_mb, "m", "world", {}),
        "zmp/target_waist": (_target_waist(zmp_ref, q[:, :3], yaw), "m", "waist", {}),
    }
    if stages == 2:
        ripple = 0.005 * np.sin(2 * np.pi * time / 0.8)
        ds["zmp/multibody_stage1"] = (zmp_mb + np.column_stack([ripple, -ripple]), "m", "world", {})
    for side in ("left", "right"):
        M = targets[side]
        ds[f"feet/{side}/position"] = (foot_path[side], "m", "world", {})
        quat = pin.SE3ToXYZQUAT(M)[3:]
        ds[f"feet/{side}/orientation"] = (np.tile(quat, (n, 1)), "", "world", {"quat_order": "xyzw"})
        ds[f"feet/{side}/yaw"] = (np.zeros(n), "rad", "world", {})
        ds[f"feet/{side}/pitch"] = (np.zeros(n), "rad", "world", {})
        ds[f"feet/{side}/contact"] = (contact[side], "", "", {})
    sole = (-0.111, 0.100, -0.062, 0.062)
    fs_pos = [targets["left"].translation, targets["right"].translation]
    fs_side, fs_land, fs_lift = [1, -1], [0.0, 0.0], [time[-1], time[-1]]
    for side, position, t_land in steps:
        fs_lift[1] = t_liftoff_right
        fs_pos.append(position)
        fs_side.append(1 if side == "left" else -1)
        fs_land.append(t_land)
        fs_lift.append(time[-1])
    fs, fs_attrs = _footstep_sets(fs_pos, np.zeros(len(fs_pos)), fs_side, fs_land, fs_lift, sole)
    ds.update(fs)
    ds["joints/q"] = (q, "m, rad", "world", {})
    ds["joints/v"] = (v, "m/s, rad/s", "local", {})
    ds["joints/a"] = (a_, "m/s^2, rad/s^2", "local", {})
    lower = model.lowerPositionLimit[7:]
    upper = model.upperPositionLimit[7:]
    ds["joints/limits/lower"] = (lower, "rad", "", {})
    ds["joints/limits/upper"] = (upper, "rad", "", {})
    ds["joints/limits/velocity"] = (model.velocityLimit[6:], "rad/s", "", {})
    ds["joints/limits/effort"] = (model.effortLimit[6:], "N.m", "", {})
    group_attrs = dict(fs_attrs)
    group_attrs["joints"] = {
        "joint_names": [str(model.names[i]) for i in range(1, model.njoints)],
        "quat_order": "xyzw",
        "legs": json.dumps(legs),
        "reference_pose": "half_sitting",
    }
    root = _root_attrs("talos", robot_text, model_str, True, T, zc, f"talos-{motion}.txt", stages,
                       "Kajita" if stages == 2 else "KajitaOneStage")
    return _write(Path(path), root, ds, group_attrs)


# --------------------------------------------------------------------------- Talos walk


def preview_gains(T: float, zc: float, preview: float, q_e: float = 1.0, r: float = 1e-6):
    """Kajita's preview-control gains (integral form) of the cart-table model."""
    from scipy.linalg import solve_discrete_are

    A = np.array([[1, T, T * T / 2], [0, 1, T], [0, 0, 1]])
    B = np.array([[T ** 3 / 6], [T * T / 2], [T]])
    C = np.array([[1, 0, -zc / G]])
    At = np.block([[np.eye(1), C @ A], [np.zeros((3, 1)), A]])
    Bt = np.vstack([C @ B, B])
    Q = np.diag([q_e, 0, 0, 0])
    P = solve_discrete_are(At, Bt, Q, r * np.eye(1))
    S = np.linalg.inv(r + Bt.T @ P @ Bt)
    K = S @ Bt.T @ P @ At
    Ac = At - Bt @ K
    X = -Ac.T @ P @ np.array([[1.0], [0], [0], [0]])
    nl = int(round(preview / T))
    gd = np.zeros(nl)
    for j in range(nl):
        gd[j] = (S @ Bt.T @ X).item()
        X = Ac.T @ X
    return A, B, C, float(K[0, 0]), K[0, 1:], gd


def preview_control(zmp_ref: np.ndarray, T: float, zc: float, preview: float = 1.6) -> np.ndarray:
    """CoM positions (N, 2) tracking ``zmp_ref`` (N, 2), expressed relative to the first sample."""
    A, B, C, gi, gx, gd = preview_gains(T, zc, preview)
    nl = gd.shape[0]
    n = zmp_ref.shape[0]
    out = np.zeros((n, 2))
    for axis in range(2):
        p0 = zmp_ref[0, axis]
        ref = np.concatenate([zmp_ref[:, axis] - p0, np.full(nl, zmp_ref[-1, axis] - p0)])
        x = np.zeros(3)
        e_sum = 0.0
        for k in range(n):
            u = -gi * e_sum - gx @ x - gd @ ref[k + 1:k + 1 + nl]
            x = A @ x + B[:, 0] * u
            e_sum += (C @ x).item() - ref[k + 1]
            out[k, axis] = x[0] + p0
    return out


def _walk_plan(q0_feet: dict, T: float, steps: list[tuple[str, float]], tss: float, tds: float,
               t_start: float, t_end: float, step_height: float, com0_xy: np.ndarray):
    """Feet paths, contacts, footsteps and the ZMP reference of a straight walk."""
    feet = {s: np.array(q0_feet[s], float) for s in ("left", "right")}
    duration = t_start + len(steps) * (tss + tds) + tds + t_end
    n = int(round(duration / T))
    time = (np.arange(n) + 1) * T
    path = {s: np.tile(feet[s], (n, 1)) for s in feet}
    contact = {s: np.ones(n, bool) for s in feet}
    fs = [(feet["left"].copy(), 1, 0.0), (feet["right"].copy(), -1, 0.0)]
    lift = [None, None]
    current = {"left": 0, "right": 1}
    knots_t, knots_p = [0.0, t_start], [com0_xy, com0_xy]
    t = t_start
    for side, dx in steps:
        support = "right" if side == "left" else "left"
        knots_t.append(t + tds)
        knots_p.append(feet[support][:2].copy())
        t += tds
        a, b = feet[side].copy(), feet[side] + np.array([dx, 0.0, 0.0])
        m = (time > t) & (time < t + tss)
        u = (time[m] - t) / tss
        path[side][m] = a + (b - a) * _smoothstep(u)[:, None]
        path[side][m, 2] = step_height * 64 * u ** 3 * (1 - u) ** 3
        path[side][time >= t + tss] = b
        contact[side][m] = False
        lift[current[side]] = t
        current[side] = len(fs)
        fs.append((b.copy(), 1 if side == "left" else -1, t + tss))
        lift.append(None)
        feet[side] = b
        knots_t.append(t + tss)
        knots_p.append(feet[support][:2].copy())
        t += tss
    mid = 0.5 * (feet["left"][:2] + feet["right"][:2])
    knots_t += [t + tds, time[-1] + 1.0]
    knots_p += [mid, mid]
    kp = np.array(knots_p)
    zmp = np.column_stack([np.interp(time, knots_t, kp[:, j]) for j in range(2)])
    lift = [time[-1] if v is None else v for v in lift]
    return time, path, contact, fs, lift, zmp


def _realize(model, data, q_ref: np.ndarray, com: np.ndarray, com0: np.ndarray, path: dict, feet_frames: dict,
             rotations: dict, idx: dict) -> np.ndarray:
    """Waist bound to the CoM (constant offset, no yaw), legs by Newton IK."""
    import pinocchio as pin

    n = com.shape[0]
    q = np.tile(q_ref, (n, 1))
    qk = q_ref.copy()
    for k in range(n):
        qk[:2] = q_ref[:2] + com[k, :2] - com0[:2]
        for side in ("left", "right"):
            qk = _leg_ik(model, data, qk, feet_frames[side], pin.SE3(rotations[side], path[side][k]), *idx[side])
        q[k] = qk
    return q


def _differences(model, q: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    import pinocchio as pin

    n = q.shape[0]
    v = np.zeros((n, model.nv))
    for k in range(n):
        lo, hi = max(k - 1, 0), min(k + 1, n - 1)
        if hi > lo:
            v[k] = pin.difference(model, q[lo], q[hi]) / ((hi - lo) * T)
    return v, np.gradient(v, T, axis=0)


def _multibody(model, data, q, v, a) -> tuple[np.ndarray, np.ndarray]:
    """Whole-body CoM (N, 3) and ZMP (N, 2) from the centroidal momentum rate."""
    import pinocchio as pin

    n = q.shape[0]
    mass = sum(i.mass for i in model.inertias)
    com, zmp = np.zeros((n, 3)), np.zeros((n, 2))
    for k in range(n):
        pin.computeCentroidalMomentumTimeVariation(model, data, q[k], v[k], a[k])
        c = data.com[0].copy()
        f = data.dhg.linear + mass * G * np.array([0, 0, 1.0])
        moment = np.cross(c, f) + data.dhg.angular
        com[k], zmp[k] = c, (-moment[1] / f[2], moment[0] / f[2])
    return com, zmp


def build_talos_walk(path: str | Path, steps: int = 4, step_length: float = 0.2, tss: float = 0.78,
                     tds: float = 0.02, t_start: float = 1.6, t_end: float = 1.6, step_height: float = 0.05,
                     T: float = 0.005, preview: float = 1.6, stages: int = 2) -> Path:
    """A straight Talos walk: Kajita preview control, waist bound to the CoM, optional second stage.

    ``steps`` swings (left first), each landing ``step_length`` ahead of the other
    foot (as ``:stepseq`` counts), then a last swing that brings the feet side by
    side. With ``stages=2`` the multibody ZMP error of the first realization is fed
    to a second preview controller whose CoM correction is added before realizing
    again (Kajita 2003's two-stage scheme, as in jrl-walkgen).
    """
    import pinocchio as pin

    model, q0, robot_text, model_str = talos()
    data = model.createData()
    frames = {s: model.getFrameId(f"{s}_sole_link") for s in ("left", "right")}
    pin.framesForwardKinematics(model, data, q0)
    start = {s: data.oMf[frames[s]].translation.copy() for s in frames}
    rot = {s: data.oMf[frames[s]].rotation.copy() for s in frames}
    com0 = pin.centerOfMass(model, data, q0).copy()
    legs = {s: [f"leg_{s}_{i}_joint" for i in range(1, 7)] for s in ("left", "right")}
    idx = {s: (np.array([model.joints[model.getJointId(j)].idx_v for j in js]),
               np.array([model.joints[model.getJointId(j)].idx_q for j in js])) for s, js in legs.items()}
    # like :stepseq, each landing is step_length ahead of the other foot
    swings = [("left" if i % 2 == 0 else "right", step_length if i == 0 else 2 * step_length) for i in range(steps)]
    swings.append(("right" if steps % 2 == 1 else "left", step_length))
    time, path_, contact, fs, lift, zmp_ref = _walk_plan(start, T, swings, tss, tds, t_start, t_end, step_height,
                                                         com0[:2])
    n = time.shape[0]
    zc = float(com0[2])
    com_xy1 = preview_control(zmp_ref, T, zc, preview)
    com1 = np.column_stack([com_xy1, np.full(n, zc)])
    q1 = _realize(model, data, q0, com1, com0, path_, frames, rot, idx)
    v1, a1 = _differences(model, q1, T)
    mbcom1, zmp_mb1 = _multibody(model, data, q1, v1, a1)
    if stages == 2:
        dcom = preview_control(zmp_ref - zmp_mb1, T, zc, preview)
        com = com1 + np.column_stack([dcom - dcom[0], np.zeros(n)])
        q = _realize(model, data, q0, com, com0, path_, frames, rot, idx)
        v, a_ = _differences(model, q, T)
        mbcom, zmp_mb = _multibody(model, data, q, v, a_)
    else:
        com, q, v, a_, mbcom, zmp_mb = com1, q1, v1, a1, mbcom1, zmp_mb1
    com_v = np.gradient(com, T, axis=0)
    com_a = np.gradient(com_v, T, axis=0)
    yaw = np.zeros(n)
    ds = {
        "time": (time, "s", "", {}),
        "com/position": (com, "m", "world", {}),
        "com/velocity": (com_v, "m/s", "world", {}),
        "com/acceleration": (com_a, "m/s^2", "world", {}),
        "com/position_stage1": (com1, "m", "world", {}),
        "com/yaw": (yaw, "rad", "world", {}),
        "com/multibody": (mbcom, "m", "world", {}),
        "zmp/reference": (zmp_ref, "m", "world", {}),
        "zmp/multibody": (zmp_mb, "m", "world", {}),
        "zmp/target_waist": (_target_waist(zmp_ref, q[:, :3], yaw), "m", "waist", {}),
    }
    if stages == 2:
        ds["zmp/multibody_stage1"] = (zmp_mb1, "m", "world", {})
    for s in ("left", "right"):
        quat = pin.SE3ToXYZQUAT(pin.SE3(rot[s], start[s]))[3:]
        ds[f"feet/{s}/position"] = (path_[s], "m", "world", {})
        ds[f"feet/{s}/orientation"] = (np.tile(quat, (n, 1)), "", "world", {"quat_order": "xyzw"})
        ds[f"feet/{s}/yaw"] = (np.zeros(n), "rad", "world", {})
        ds[f"feet/{s}/pitch"] = (np.zeros(n), "rad", "world", {})
        ds[f"feet/{s}/contact"] = (contact[s], "", "", {})
    fsets, fs_attrs = _footstep_sets([f[0] for f in fs], np.zeros(len(fs)), [f[1] for f in fs],
                                     [f[2] for f in fs], lift, (-0.111, 0.100, -0.062, 0.062))
    ds.update(fsets)
    ds["joints/q"] = (q, "m, rad", "world", {})
    ds["joints/v"] = (v, "m/s, rad/s", "local", {})
    ds["joints/a"] = (a_, "m/s^2, rad/s^2", "local", {})
    ds["joints/limits/lower"] = (model.lowerPositionLimit[7:], "rad", "", {})
    ds["joints/limits/upper"] = (model.upperPositionLimit[7:], "rad", "", {})
    ds["joints/limits/velocity"] = (model.velocityLimit[6:], "rad/s", "", {})
    ds["joints/limits/effort"] = (model.effortLimit[6:], "N.m", "", {})
    group_attrs = dict(fs_attrs)
    group_attrs["joints"] = {"joint_names": [str(model.names[i]) for i in range(1, model.njoints)],
                             "quat_order": "xyzw", "legs": json.dumps(legs), "reference_pose": "half_sitting"}
    root = _root_attrs("talos", robot_text, model_str, True, T, zc, f"talos-walk-{steps}.txt", stages,
                       "Kajita" if stages == 2 else "KajitaOneStage")
    return _write(Path(path), root, ds, group_attrs)


# --------------------------------------------------------------------------- point mass


def build_point_mass(path: str | Path, steps: int = 4, step_length: float = 0.2, T: float = 0.005,
                     tss: float = 0.78, tds: float = 0.02, stand: float = 1.0, step_height: float = 0.05) -> Path:
    """A cart-table (``hrp2-lipm``) walk straight ahead: no ``/joints``, no multibody ZMP.

    The feet alternate, right first; the ZMP reference sits under the support
    foot (moving linearly during double support); the CoM is the ZMP smoothed by a
    moving average (plausible, not a preview controller).
    """
    text = (REPO / "robots" / "hrp2-lipm.toml").read_text(encoding="utf-8")
    x0, y0, zc = 0.0094903, 0.095, 0.807709
    feet = {"left": np.array([x0, y0, 0.0]), "right": np.array([x0, -y0, 0.0])}
    fs_pos = [feet["left"].copy(), feet["right"].copy()]
    fs_side = [1, -1]
    fs_land = [0.0, 0.0]
    fs_lift = [None, None]
    current = {"left": 0, "right": 1}  # footstep index each foot stands on
    phases = []  # (t0, t1, kind, swing side, from, to)
    t = stand
    swing = "right"
    for i in range(steps):
        phases.append((t, t + tds, "ds"))
        t += tds
        start = feet[swing].copy()
        other = "left" if swing == "right" else "right"
        # the last step brings the feet side by side
        end = start + np.array([step_length, 0.0, 0.0]) if i < steps - 1 else np.array([feet[other][0], start[1], 0.0])
        phases.append((t, t + tss, swing, start, end))
        fs_lift[current[swing]] = t
        current[swing] = len(fs_pos)
        fs_pos.append(end.copy())
        fs_side.append(1 if swing == "left" else -1)
        fs_land.append(t + tss)
        fs_lift.append(None)
        feet[swing] = end
        t += tss
        swing = "left" if swing == "right" else "right"
    duration = t + stand + 0.5
    n = int(round(duration / T))
    time = (np.arange(n) + 1) * T

    # feet positions and contacts
    pos = {s: np.zeros((n, 3)) for s in ("left", "right")}
    contact = {s: np.ones(n, bool) for s in ("left", "right")}
    cur = {"left": np.array([x0, y0, 0.0]), "right": np.array([x0, -y0, 0.0])}
    for s in cur:
        pos[s][:] = cur[s]
    for ph in phases:
        if ph[2] == "ds":
            continue
        t0, t1, side, a, b = ph
        m = (time >= t0) & (time < t1)
        s = (time[m] - t0) / (t1 - t0)
        pos[side][m] = a + (b - a) * _smoothstep(s)[:, None]
        pos[side][m, 2] = step_height * np.sin(np.pi * s) ** 2
        pos[side][time >= t1] = b
        contact[side][m] = False

    # ZMP reference: under the support foot, or the feet's midpoint / moving in double support
    zmp = np.zeros((n, 2))
    for k in range(n):
        lc, rc = contact["left"][k], contact["right"][k]
        if lc and not rc:
            zmp[k] = pos["left"][k, :2]
        elif rc and not lc:
            zmp[k] = pos["right"][k, :2]
        else:
            zmp[k] = np.nan
    mid = 0.5 * (pos["left"][:, :2] + pos["right"][:, :2])
    zmp[0] = mid[0]
    zmp[-1] = mid[-1]
    for j in range(2):
        bad = np.isnan(zmp[:, j])
        zmp[bad, j] = np.interp(time[bad], time[~bad], zmp[~bad, j])
    w = int(0.3 / T)
    kernel = np.ones(w) / w
    padded = np.pad(zmp, ((w, w), (0, 0)), mode="edge")
    com_xy = np.column_stack([np.convolve(padded[:, j], kernel, "same")[w:-w] for j in range(2)])
    com = np.column_stack([com_xy, np.full(n, zc)])
    com_v = np.gradient(com, T, axis=0)
    com_a = np.gradient(com_v, T, axis=0)
    yaw = np.zeros(n)

    t_end = float(time[-1])
    ds = {
        "time": (time, "s", "", {}),
        "com/position": (com, "m", "world", {}),
        "com/velocity": (com_v, "m/s", "world", {}),
        "com/acceleration": (com_a, "m/s^2", "world", {}),
        "com/position_stage1": (com, "m", "world", {}),
        "com/yaw": (yaw, "rad", "world", {}),
        "zmp/reference": (zmp, "m", "world", {}),
        "zmp/target_waist": (_target_waist(zmp, com, yaw), "m", "waist", {}),
    }
    for s in ("left", "right"):
        ds[f"feet/{s}/position"] = (pos[s], "m", "world", {})
        ds[f"feet/{s}/orientation"] = (_yaw_quat(np.zeros(n)), "", "world", {"quat_order": "xyzw"})
        ds[f"feet/{s}/yaw"] = (np.zeros(n), "rad", "world", {})
        ds[f"feet/{s}/pitch"] = (np.zeros(n), "rad", "world", {})
        ds[f"feet/{s}/contact"] = (contact[s], "", "", {})
    fs_lift = [t_end if v is None else v for v in fs_lift]
    fs, fs_attrs = _footstep_sets(np.array(fs_pos), np.zeros(len(fs_pos)), fs_side, fs_land, fs_lift,
                                  (-0.1086, 0.1086, -0.069, 0.069))
    ds.update(fs)
    root = _root_attrs("hrp2-lipm", text, "point mass", False, T, zc, "hrp2-walk.txt", 1, "KajitaOneStage")
    return _write(Path(path), root, ds, fs_attrs)


# --------------------------------------------------------------------------- bad files


def truncated_copy(src: Path, dst: Path, fraction: float = 0.5) -> Path:
    data = Path(src).read_bytes()
    Path(dst).write_bytes(data[: int(len(data) * fraction)])
    return Path(dst)


def corrupt_copy(src: Path, dst: Path) -> Path:
    """Overwrite the middle half of the file with garbage (the superblock stays intact)."""
    data = bytearray(Path(src).read_bytes())
    rng = np.random.default_rng(0)
    a, b = len(data) // 4, 3 * len(data) // 4
    data[a:b] = rng.integers(0, 256, b - a, dtype=np.uint8).tobytes()
    Path(dst).write_bytes(bytes(data))
    return Path(dst)


def corrupt_dataset_copy(src: Path, dst: Path, name: str = "com/position") -> Path:
    """Garble the first compressed chunk of one dataset: the metadata stays readable, the data does not."""
    shutil.copyfile(src, dst)
    with h5py.File(dst, "r") as f:
        info = f[name].id.get_chunk_info(0)
        offset, size = info.byte_offset, info.size
    data = bytearray(Path(dst).read_bytes())
    data[offset:offset + size] = bytes((b ^ 0x5A) for b in data[offset:offset + size])
    Path(dst).write_bytes(bytes(data))
    return Path(dst)


def foreign_file(dst: Path) -> Path:
    """A valid HDF5 file that is not an hwpg trajectory."""
    with h5py.File(dst, "w") as f:
        f.attrs["format"] = "something-else"
        f["time"] = np.arange(10.0)
    return Path(dst)


def future_version_copy(src: Path, dst: Path, version: int = 99) -> Path:
    shutil.copyfile(src, dst)
    with h5py.File(dst, "r+") as f:
        f.attrs["format_version"] = version
    return Path(dst)
