"""Deterministic synthetic scenes, generated in code.

room   an indoor room (floor, ceiling, four walls, boxes) seen by a simulated
       640x480 depth camera (ray casting against axis-aligned boxes, depth noise
       growing with range like a structured-light sensor), voxel-filtered to ~N points.
blobs  Gaussian blobs with known parameters, for tests.
nav    see the navigation work; not here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.update import Params
from ..paths import shared_data_dir

# Room: x in [0, 6], y in [0, 5], z (up) in [0, 2.8] metres.
ROOM_LO = np.array([0.0, 0.0, 0.0])
ROOM_HI = np.array([6.0, 5.0, 2.8])
# Furniture as (lo, hi) boxes.
BOXES = [
    ((3.6, 1.2, 0.0), (4.6, 2.0, 0.75)),  # table
    ((4.9, 3.4, 0.0), (5.8, 4.9, 1.9)),  # cupboard
    ((2.0, 3.6, 0.0), (2.6, 4.2, 0.45)),  # crate
    ((1.2, 0.3, 0.0), (2.2, 0.9, 1.1)),  # shelf
    ((3.0, 2.8, 0.0), (3.4, 3.2, 1.4)),  # column-like box
]
CAMERA = dict(width=640, height=480, fx=525.0, fy=525.0, cx=319.5, cy=239.5, max_range=8.0)


def _look_at(eye: np.ndarray, target: np.ndarray, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Rotation camera->world for a camera (x right, y down, z forward) looking at target."""
    f = target - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, np.asarray(up, np.float64))
    r /= np.linalg.norm(r)
    d = np.cross(f, r)
    return np.stack([r, d, f], axis=1)


def _ray_box(o: np.ndarray, dirs: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """Slab test: entry and exit distances (M,) of rays o + t*dirs against one box."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
        t1 = (lo - o) * inv
        t2 = (hi - o) * inv
    tmin = np.nanmax(np.minimum(t1, t2), axis=1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=1)
    return tmin, tmax


def depth_camera_room(
    eye=(0.4, 0.4, 1.5), target=(4.5, 3.5, 0.8), noise=0.0015, seed: int = 0, stride: int = 1
) -> np.ndarray:
    """Points (M,3) in metres, world frame, seen from ``eye``; deterministic for a seed."""
    cam = CAMERA
    rng = np.random.default_rng(seed)
    eye = np.asarray(eye, np.float64)
    rot = _look_at(eye, np.asarray(target, np.float64))
    v, u = np.mgrid[0 : cam["height"] : stride, 0 : cam["width"] : stride]
    rays_c = np.stack(
        [(u.ravel() - cam["cx"]) / cam["fx"], (v.ravel() - cam["cy"]) / cam["fy"], np.ones(u.size)], axis=1
    )
    dirs = rays_c @ rot.T  # not normalised: t is then depth along the optical axis
    # inside of the room: the exit distance
    _, t_room = _ray_box(eye, dirs, ROOM_LO, ROOM_HI)
    t = t_room.copy()
    for lo, hi in BOXES:
        tmin, tmax = _ray_box(eye, dirs, np.asarray(lo), np.asarray(hi))
        hit = (tmax >= tmin) & (tmin > 0)
        t = np.where(hit & (tmin < t), tmin, t)
    ok = (t > 0.3) & (t < cam["max_range"])
    t = t[ok]
    # structured-light depth noise: sigma ~ noise * depth^2
    t = t + rng.normal(0.0, 1.0, t.shape) * noise * t * t
    return eye + dirs[ok] * t[:, None]


def room(n_target: int = 90_000, seed: int = 0) -> np.ndarray:
    """The default scene: the depth-camera room voxel-filtered to about ``n_target`` points."""
    from .io import voxel_downsample_to

    pts = depth_camera_room(seed=seed)
    return voxel_downsample_to(pts, n_target)


def room_walk_poses(frames: int = 16, step_m: float = 0.02, turn_deg: float = 1.0) -> list[np.ndarray]:
    """Camera-to-world 4x4 poses of :func:`room_walk`: the camera walks ``step_m`` per frame (0.6 m/s
    at 30 fps, a hand-held pace) along a fixed heading and turns ``turn_deg`` per frame about the
    vertical."""
    eye0, tgt0 = np.array([0.4, 0.4, 1.5]), np.array([4.5, 3.5, 0.8])
    walk = np.array([1.0, 0.6, 0.0]) / np.linalg.norm([1.0, 0.6, 0.0])
    d = tgt0 - eye0
    out = []
    for i in range(frames):
        eye = eye0 + i * step_m * walk
        a = np.radians(i * turn_deg)
        tgt = eye + np.array([d[0] * np.cos(a) - d[1] * np.sin(a), d[0] * np.sin(a) + d[1] * np.cos(a), d[2]])
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = _look_at(eye, tgt), eye
        out.append(T)
    return out


def room_walk(frames: int = 16, n_target: int | None = 30_000, seed: int = 0, step_m: float = 0.02,
              turn_deg: float = 1.0):
    """A depth-camera sequence through the room, for streams and odometry with a known motion
    (:func:`room_walk_poses`); yields (name, cloud in the camera frame, voxel-filtered to about
    ``n_target``) per frame, each with its own depth noise."""
    from .io import voxel_downsample_to

    for i, T in enumerate(room_walk_poses(frames, step_m, turn_deg)):
        eye, rot = T[:3, 3], T[:3, :3]
        pts = depth_camera_room(eye=eye, target=eye + rot[:, 2], seed=seed + i)
        cam = (pts - eye) @ rot
        yield f"room-walk-{i:03d}", (cam if n_target is None else voxel_downsample_to(cam, n_target))


@dataclass
class Blobs:
    points: np.ndarray
    truth: Params
    labels: np.ndarray


def blobs(k: int = 4, n: int = 4000, seed: int = 0, spread: float = 2.0, shuffle: bool = True,
          equal: bool = False) -> Blobs:
    """k axis-aligned Gaussian blobs with known weights, means and variances (metres).

    Centres are at least 12 of the largest sigma apart (rejection sampling in +-spread, the box
    widened by a quarter whenever a blob finds no room, so every seed and k gives a scene), so the
    blobs are well separated. ``shuffle=False`` keeps the points grouped by blob (and with
    ``equal=True`` every blob has n // k points), so that equal-interval sampling of the
    initial means takes one point from each blob.
    """
    rng = np.random.default_rng(seed)
    sig = rng.uniform(0.05, 0.2, size=(k, 3))
    mu = np.zeros((k, 3))
    box = spread
    for i in range(k):
        while True:  # a blob that finds no room in 10,000 tries widens the box by a quarter for it and the rest
            for _ in range(10_000):
                c = rng.uniform(-box, box, size=3)
                if i == 0 or np.min(np.linalg.norm(mu[:i] - c, axis=1)) > 12 * 0.2:
                    break
            else:
                box *= 1.25
                continue
            break
        mu[i] = c
    if equal:
        counts = np.full(k, n // k)
        counts[: n - counts.sum()] += 1
    else:
        w = rng.uniform(0.5, 1.5, size=k)
        counts = rng.multinomial(n, w / w.sum())
    lab = np.repeat(np.arange(k), counts)
    pts = mu[lab] + rng.normal(size=(n, 3)) * sig[lab]
    if shuffle:
        perm = rng.permutation(n)
        pts, lab = pts[perm], lab[perm]
    return Blobs(points=pts, truth=Params(pi=counts / n, mu=mu, var=sig**2), labels=lab)


SCENES = {"room": room}


# ------------------------------------------------------------------ real data (../shared/data)



TUM_FR3 = "tum_rgbd/fr3_long_office_household"
DATA_SCENES = {
    "bunny": "stanford_bunny/reconstruction/bun_zipper.ply",
    "tum-fr3": TUM_FR3,
    "pcl-office": "pcl_indoor_depth/office1.pcd",
    "pcl-room-scan": "pcl_indoor_depth/room_scans/room_scan1.pcd",  # a 360-degree laser scan, ~30 m wide
}


DEPTH_SCENES = ("tum-fr3",)


def load_scene(name: str, n_target: int | None = None, seed: int = 0, max_depth: float | None = None) -> np.ndarray:
    """A named scene in metres: 'room', 'blobs', or a real one from ../shared/data.

    ``max_depth`` cuts the depth-image scenes (DEPTH_SCENES) at that depth, in metres."""
    from .io import InputError, depth_to_cloud, load_cloud, read_tum_camera, voxel_downsample_to

    if max_depth is not None and name not in DEPTH_SCENES:
        raise InputError(f"--max-depth applies to depth images (scenes {', '.join(DEPTH_SCENES)}), not {name!r}")

    if name == "room":
        return room(n_target or 90_000, seed=seed)
    if name == "blobs":
        return blobs(k=8, n=n_target or 8000, seed=seed).points
    if name not in DATA_SCENES:
        raise InputError(f"unknown scene {name!r}; choose one of room, blobs, {', '.join(DATA_SCENES)}")
    root = shared_data_dir()
    if root is None:
        raise InputError(f"scene {name!r} needs ../shared/data (or $GAME_SHARED_DATA); not found")
    path = root / DATA_SCENES[name]
    if name == "tum-fr3":
        cam = read_tum_camera(path / "camera.txt")
        first = sorted((path / "depth").glob("*.png"))[0]
        pts = depth_to_cloud(first, cam["fx"], cam["fy"], cam["cx"], cam["cy"], cam["depth_scale"], max_depth)
    else:
        pts = load_cloud(path, drop_invalid=True)
    return voxel_downsample_to(pts, n_target) if n_target else pts
