"""Point-cloud I/O through open3d, and the .gmm map format.

Every loader returns float64 (N,3) metres, finite, N >= 1, or raises InputError
with a one-line message (the CLI turns it into exit status 2).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from ..core.update import Params


class InputError(ValueError):
    """Bad user input: a one-line message, exit status 2 in the CLI."""


def _o3d():
    import open3d as o3d  # imported lazily: ~1 s

    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    return o3d


def check_points(pts: np.ndarray, what: str = "point cloud") -> np.ndarray:
    a = np.asarray(pts, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"{what}: expected an (N, 3) array, got shape {a.shape}")
    if a.shape[0] == 0:
        raise InputError(f"{what}: no points (N = 0)")
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        raise InputError(f"{what}: {int(bad.sum())} point(s) have NaN or inf coordinates")
    return a


def load_cloud(path: str | os.PathLike, drop_invalid: bool = False) -> np.ndarray:
    """PLY, PCD (or XYZ/PTS) through open3d.

    Non-finite points are an error unless ``drop_invalid`` (organized depth-camera
    clouds mark missing pixels with NaN; dropping them is then the intent).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    ext = p.suffix.lower()
    if ext not in (".ply", ".pcd", ".xyz", ".xyzn", ".xyzrgb", ".pts"):
        raise InputError(f"{p}: unsupported point-cloud format {ext!r} (use .ply, .pcd, .xyz, .pts)")
    o3d = _o3d()
    pc = o3d.io.read_point_cloud(str(p), remove_nan_points=False, remove_infinite_points=False)
    pts = np.asarray(pc.points)
    if pts.shape[0] == 0:
        raise InputError(f"{p}: no points could be read (empty or malformed file)")
    if drop_invalid:
        pts = pts[np.isfinite(pts).all(axis=1)]
    try:
        return check_points(pts, str(p))
    except InputError as exc:
        if "NaN" in str(exc):
            raise InputError(f"{exc} (an organized cloud? pass --drop-invalid to drop them)") from None
        raise


def depth_to_cloud(depth_png: str | os.PathLike, fx: float, fy: float, cx: float, cy: float,
                   depth_scale: float = 5000.0, max_depth: float | None = None) -> np.ndarray:
    """A TUM-format 16-bit depth PNG (value / depth_scale = metres, 0 = no data) -> camera-frame cloud.

    ``max_depth`` (metres): drop pixels farther than that (off unless given)."""
    p = Path(depth_png)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    o3d = _o3d()
    img = o3d.io.read_image(str(p))
    if np.asarray(img).size == 0:
        raise InputError(f"{p}: not a readable depth image")
    arr = np.asarray(img)
    if arr.dtype != np.uint16:
        raise InputError(f"{p}: expected a 16-bit depth PNG, got {arr.dtype}")
    h, w = arr.shape[:2]
    intr = o3d.camera.PinholeCameraIntrinsic(w, h, fx, fy, cx, cy)
    pc = o3d.geometry.PointCloud.create_from_depth_image(
        img, intr, depth_scale=depth_scale, depth_trunc=1e9 if max_depth is None else max_depth,
        project_valid_depth_only=True
    )
    what = str(p) if max_depth is None else f"{p} (depth <= {max_depth:g} m)"
    return check_points(np.asarray(pc.points), what)


def read_tum_camera(path: str | os.PathLike) -> dict:
    """camera.txt as in ../shared/data/tum_rgbd: '#' comments, then 'fx fy cx cy [depth_scale ...]'."""
    for line in Path(path).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        try:
            vals = [float(v) for v in line.split()]
        except ValueError:
            raise InputError(f"{path}: cannot parse intrinsics line {line!r}") from None
        if len(vals) < 4:
            break
        cam = dict(fx=vals[0], fy=vals[1], cx=vals[2], cy=vals[3])
        cam["depth_scale"] = vals[4] if len(vals) > 4 else 5000.0
        return cam
    raise InputError(f"{path}: no 'fx fy cx cy' line")


def voxel_downsample(pts: np.ndarray, voxel: float) -> np.ndarray:
    o3d = _o3d()
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(pts, np.float64)))
    return np.asarray(pc.voxel_down_sample(voxel).points)


def voxel_downsample_to(pts: np.ndarray, n_target: int, tol: float = 0.02) -> np.ndarray:
    """Voxel filter with the voxel size found by bisection so that N is within tol of n_target.

    If the cloud already has at most n_target points it is returned unchanged.
    """
    pts = check_points(pts)
    if n_target < 1:
        raise InputError(f"target point count must be >= 1, got {n_target}")
    if pts.shape[0] <= n_target:
        return pts
    ext = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    lo, hi = 1e-6 * ext, ext
    best = pts
    for _ in range(60):
        mid = np.sqrt(lo * hi)
        out = voxel_downsample(pts, mid)
        n = out.shape[0]
        if abs(n - n_target) <= tol * n_target:
            return out
        if n > n_target:
            lo = mid
        else:
            hi = mid
            best = out
    return best


# ------------------------------------------------------------------ .gmm
def write_gmm(path: str | os.PathLike, p: Params) -> None:
    """gira3d-style CSV: one row per component: mean (3), covariance (9, row-major), weight.

    Written to a temporary file and renamed, so a failure leaves no half-written map.
    """
    k = p.k
    cov = np.zeros((k, 9))
    cov[:, 0], cov[:, 4], cov[:, 8] = p.var[:, 0], p.var[:, 1], p.var[:, 2]
    rows = np.hstack([p.mu, cov, p.pi[:, None]])
    atomic_write(path, "\n".join(",".join(f"{v:.9g}" for v in row) for row in rows) + "\n")


def read_gmm_full(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Any .gmm (full covariances allowed): weights (K,), means (K,3), covariances (K,3,3)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    try:
        rows = np.loadtxt(p, delimiter=",", ndmin=2)
    except ValueError as exc:
        raise InputError(f"{p}: not a .gmm file ({exc})") from None
    if rows.ndim != 2 or rows.shape[0] == 0 or rows.shape[1] != 13:
        raise InputError(f"{p}: expected rows of 13 values (mean 3, covariance 9, weight), got {rows.shape}")
    if not np.all(np.isfinite(rows)):
        raise InputError(f"{p}: NaN or inf in the map")
    cov = rows[:, 3:12].reshape(-1, 3, 3)
    if not np.allclose(cov, cov.transpose(0, 2, 1), rtol=1e-6, atol=1e-12):
        raise InputError(f"{p}: a covariance is not symmetric")
    if np.any(rows[:, 12] < 0) or rows[:, 12].sum() <= 0:
        raise InputError(f"{p}: weights must be >= 0 and not all 0")
    return rows[:, 12].copy(), rows[:, :3].copy(), cov


def read_gmm(path: str | os.PathLike) -> Params:
    """A diagonal-covariance .gmm (what GAME writes); full covariances are an error here."""
    w, mu, cov = read_gmm_full(path)
    off = cov - cov * np.eye(3)
    if np.any(np.abs(off) > 1e-12 * np.abs(cov).max()):
        raise InputError(f"{path}: the map has full covariances; GAME's maps are diagonal")
    return Params(pi=w, mu=mu, var=np.stack([cov[:, 0, 0], cov[:, 1, 1], cov[:, 2, 2]], axis=1))


def write_json(path: str | os.PathLike, obj) -> None:
    """A JSON report, written atomically."""
    import json

    atomic_write(path, json.dumps(obj, indent=2) + "\n")


def atomic_write(path: str | os.PathLike, text: str | bytes) -> None:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(text, bytes) else "w"
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.")
    try:
        with os.fdopen(fd, mode) as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
