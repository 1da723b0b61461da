"""Frame-to-frame D2D odometry on TUM RGB-D fr3/long_office_household (the paper's Fig. 4).

Each depth frame becomes a cloud in its camera frame, voxel-filtered to about N points,
and a K = 128 map. The map of frame i is registered onto the map of frame i-1 from the
identity (consecutive frames are 33 ms apart), and the relative motions are chained from
the first frame's ground-truth pose. Only frames with a ground-truth pose within 20 ms
are used. Errors per frame: relative pose error (translation mm, rotation deg) against
the ground-truth relative motion, and the absolute position error of the chained pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..core import fitting
from . import register, stream
from .io import depth_to_cloud, read_tum_camera, voxel_downsample_to
from .study import Study

GT_MAX_DT = 0.02

# (label, preset, init): Fig. 4 (a) random vs K-means initialisation (float), (b) float vs Exp3 vs Exp5;
# and the stream (pymodel.apps.stream: frame 0 cold, every later frame's EM from the previous map,
# stopped by pymodel.core.converge)
CONFIGS = {
    "float-kmeans": ("exp1", "interval"),
    "float-random": ("exp1", "random"),
    "exp3-kmeans": ("exp3", "interval"),
    "exp5-kmeans": ("exp5", "interval"),
    "float-stream": ("exp1", "stream"),
    "exp5-stream": ("exp5", "stream"),
}


def pose_matrix(v) -> np.ndarray:
    """tx ty tz qx qy qz qw -> 4x4 camera-to-world."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(v[3:7]).as_matrix()
    T[:3, 3] = v[:3]
    return T


def read_groundtruth(path: Path) -> tuple[np.ndarray, np.ndarray]:
    rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    a = np.array(rows, dtype=np.float64)
    return a[:, 0], a[:, 1:8]


def frames_with_gt(root: Path) -> list[tuple[float, Path, np.ndarray]]:
    """(timestamp, depth png, ground-truth pose) for the frames with a pose within 20 ms, in time order."""
    ts, poses = read_groundtruth(root / "groundtruth.txt")
    out = []
    for ln in (root / "depth.txt").read_text().splitlines():
        if not ln.strip() or ln.startswith("#"):
            continue
        t, f = ln.split()[:2]
        t = float(t)
        j = int(np.argmin(np.abs(ts - t)))
        if abs(ts[j] - t) <= GT_MAX_DT:
            out.append((t, root / f, pose_matrix(poses[j])))
    return sorted(out, key=lambda r: r[0])


def odometry_frames(root: Path, max_frames: int | None = None) -> list[tuple[float, Path, np.ndarray]]:
    """The consecutive run of frames with ground truth (frame 17 is 2.3 s later and is not an odometry step)."""
    frames = frames_with_gt(root)
    dts = np.diff([f[0] for f in frames])
    cut = int(np.argmax(dts > 0.1)) + 1 if np.any(dts > 0.1) else len(frames)
    return frames[:cut][: max_frames or None]


def frame_cloud(root: Path, depth_png: Path, n_points: int, max_depth: float | None = None) -> np.ndarray:
    """One frame's cloud as the odometry maps it: camera frame, voxel-filtered to about n_points."""
    cam = read_tum_camera(root / "camera.txt")
    pts = depth_to_cloud(depth_png, cam["fx"], cam["fy"], cam["cx"], cam["cy"], cam["depth_scale"], max_depth)
    return voxel_downsample_to(pts, n_points)


@dataclass
class Run:
    label: str
    rel_trans_mm: list[float] = field(default_factory=list)
    rel_rot_deg: list[float] = field(default_factory=list)
    abs_trans_mm: list[float] = field(default_factory=list)
    est_xyz: list[list[float]] = field(default_factory=list)
    passes: list[int] = field(default_factory=list)  # per frame
    step_ratio: list[float] = field(default_factory=list)  # per step: estimated / true translation length


def run(root: Path, n_points: int = 30_000, k: int = 128, max_frames: int | None = None, configs=None,
        km_iters: int = 10, em_iters: int = 25, seed: int = 0, progress: bool = True,
        max_depth: float | None = None, stream_tol: float | None = None):
    frames = odometry_frames(root, max_frames)
    clouds = [frame_cloud(root, f[1], n_points, max_depth) for f in frames]
    gt = [f[2] for f in frames]
    runs = run_clouds(clouds, gt, k, configs, km_iters, em_iters, seed, progress, stream_tol)
    return runs, [g[:3, 3].tolist() for g in gt], [f[0] for f in frames]


def run_clouds(clouds: list[np.ndarray], gt: list[np.ndarray], k: int = 128, configs=None, km_iters: int = 10,
               em_iters: int = 25, seed: int = 0, progress: bool = True, stream_tol: float | None = None) -> dict:
    """Maps of every cloud per configuration, registered frame to frame; errors against the
    camera-to-world poses ``gt``. ``stream_tol``: the stream configurations' tolerance for warm
    frames (None: the stream's default)."""
    from tqdm import tqdm

    runs = {}
    configs = configs or list(CONFIGS)
    bar = tqdm(total=len(configs) * len(clouds), desc="odometry", unit="map", disable=not progress or None)
    for label in configs:
        preset_name, init = CONFIGS[label]
        r = Run(label)
        if init == "stream":
            s = stream.StreamSettings(k=k, backend="float" if preset_name == "exp1" else "fixed", preset=preset_name,
                                      km_iters=km_iters, em_iters=em_iters, tol=stream_tol)
            streamed = stream.run([(str(i), c) for i, c in enumerate(clouds)], s, progress=lambda _f: bar.update())
            maps = [f.params for f in streamed]
            r.passes = [f.passes for f in streamed]
        else:
            maps = []
            for c in clouds:
                maps.append(fitting.fit_map(c, k, preset_name, km_iters if init == "interval" else 0,
                                            em_iters, init=init, seed=seed))
                bar.update()
            r.passes = [(km_iters if init == "interval" else 0) + em_iters] * len(clouds)
        P = gt[0].copy()
        r.est_xyz.append(P[:3, 3].tolist())
        for i in range(1, len(maps)):
            T = register.register(maps[i], maps[i - 1], init=np.eye(4)).T  # camera i -> camera i-1
            T_gt = np.linalg.inv(gt[i - 1]) @ gt[i]
            r.rel_trans_mm.append(1000 * register.translation_error(T, T_gt))
            r.rel_rot_deg.append(register.rotation_error_deg(T, T_gt))
            r.step_ratio.append(float(np.linalg.norm(T[:3, 3]) / max(np.linalg.norm(T_gt[:3, 3]), 1e-12)))
            P = P @ T
            r.est_xyz.append(P[:3, 3].tolist())
            r.abs_trans_mm.append(1000 * float(np.linalg.norm(P[:3, 3] - gt[i][:3, 3])))
        runs[label] = r
    bar.close()
    return runs


def markdown(runs: dict, title: str) -> str:
    rows = [f"**{title}**", "",
            "| configuration | passes per frame (mean) | RPE translation mean (mm) | median | RPE rotation mean (deg) "
            "| median | final position error (mm) | step estimated / true (median) |",
            "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for lab, r in runs.items():
        rows.append(f"| {lab} | {np.mean(r.passes):.2f} | {np.mean(r.rel_trans_mm):.2f} | "
                    f"{np.median(r.rel_trans_mm):.2f} | {np.mean(r.rel_rot_deg):.3f} | "
                    f"{np.median(r.rel_rot_deg):.3f} | {r.abs_trans_mm[-1]:.2f} | {np.median(r.step_ratio):.2f} |")
    return "\n".join(rows)


COLOURS = {"float-kmeans": "tab:blue", "float-random": "tab:orange", "exp3-kmeans": "tab:red",
           "exp5-kmeans": "tab:green", "float-stream": "tab:purple", "exp5-stream": "tab:olive"}


def plot(path, runs: dict, gt_xyz, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import save_png

    g = np.array(gt_xyz)
    fig, axes = plt.subplots(1, 3, figsize=(16, 5))
    panels = (("(a) initialisation", ["float-kmeans", "float-random"]),
              ("(b) quantisation and streaming", ["float-kmeans", "exp3-kmeans", "exp5-kmeans", "float-stream",
                                                  "exp5-stream"]))
    for lab, r in runs.items():
        axes[2].plot(range(1, len(r.rel_trans_mm) + 1), r.rel_trans_mm, ".-", label=lab, color=COLOURS[lab])
    axes[2].set_title("relative translation error per frame")
    axes[2].set_xlabel("step")
    axes[2].set_ylabel("RPE translation [mm]")
    axes[2].legend(fontsize=8)
    for ax, (name, labels) in zip(axes[:2], panels, strict=True):
        ax.plot(g[:, 0] * 1000, g[:, 1] * 1000, "k.-", label="ground truth")
        for lab in labels:
            if lab in runs:
                e = np.array(runs[lab].est_xyz)
                ax.plot(e[:, 0] * 1000, e[:, 1] * 1000, ".-", label=lab, color=COLOURS[lab])
        ax.set_title(name)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=8)
    fig.suptitle(title + " (top-down)")
    fig.tight_layout()
    save_png(fig, path)


def study(root: Path | None, n_points: int = 30_000, k: int = 128, max_frames: int | None = None, km_iters: int = 10,
          em_iters: int = 25, seed: int = 0, quick: bool = False, max_depth: float | None = None,
          scene: str | None = None, stream_tol: float | None = None) -> Study:
    """`game odometry` on the TUM sequence in ``root``, or on ``scene`` "room-walk" (the synthetic
    walk, its poses known exactly); ``max_depth`` (m) cuts every TUM frame (off unless given)."""
    if quick:
        n_points, k, max_frames, km_iters, em_iters = 3000, 16, 3, 3, 5
    if scene == "room-walk":
        from . import scenes

        nf = max_frames or 16
        clouds = [c for _, c in scenes.room_walk(nf, n_points, seed)]
        poses = scenes.room_walk_poses(nf)
        runs = run_clouds(clouds, poses, k, None, km_iters, em_iters, seed, stream_tol=stream_tol)
        gt, ts = [g[:3, 3].tolist() for g in poses], list(range(nf))
        title = f"room walk (synthetic, 2 cm and 1 deg per frame): {nf} frames, N~{n_points} per frame, K={k}"
    else:
        runs, gt, ts = run(root, n_points, k, max_frames, km_iters=km_iters, em_iters=em_iters, seed=seed,
                           max_depth=max_depth, stream_tol=stream_tol)
        cut = "" if max_depth is None else f", depth <= {max_depth:g} m"
        title = f"TUM fr3/long_office_household: {len(gt)} frames, N~{n_points} per frame, K={k}{cut}"
    rec = {"protocol": {"n_points": n_points, "k": k, "frames": len(gt), "km_iters": km_iters, "em_iters": em_iters,
                        "seed": seed, "max_depth_m": max_depth, "timestamps": ts, "scene": scene or "tum-fr3",
                        "stream_tol": stream_tol},
           "groundtruth_xyz": gt, "runs": {lab: r.__dict__ for lab, r in runs.items()}}
    return Study("odometry", markdown(runs, title), rec, lambda path: plot(path, runs, gt, title))
