"""Point-cloud I/O (open3d, after pymodel.apps.cloudfiles has checked the file), the .gmm map
format, and outputs written all-or-nothing.

Every loader returns float64 (N,3) metres, finite, N >= 1, or raises InputError
with a one-line message (the CLI turns it into exit status 2).
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from ..core.update import Params
from . import cloudfiles

__all__ = ["InputError", "load_cloud", "depth_to_cloud", "read_tum_camera", "check_points", "voxel_downsample_to",
           "write_gmm", "read_gmm", "read_gmm_full", "write_json", "atomic_write", "Outputs", "check_target"]


def _o3d():
    import open3d as o3d  # imported lazily: ~1 s

    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    return o3d


@contextlib.contextmanager
def quiet_native():
    """Silence what native code prints on fds 1 and 2 (open3d's RPly and file-format messages), so
    the user sees only our one line; Python's own streams are flushed first and unaffected after."""
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


CLOUD_EXTS = (".ply", ".pcd", *cloudfiles.LAS_EXTS, *cloudfiles.XYZ_COLUMNS)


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


def load_cloud(path: str | os.PathLike, drop_invalid: bool = False, skip_bad_rows: bool = False) -> np.ndarray:
    """A point-cloud file as (N, 3) float64: PLY and PCD (checked against their headers, then x, y, z
    read by name, any order, type and byte order: pymodel.apps.cloudfiles), LAS/LAZ (scaled and
    offset as the header says), or XYZ/XYZN/XYZRGB/PTS (every row parsed; a bad row is an error
    naming its line unless ``skip_bad_rows``).

    Non-finite points are an error unless ``drop_invalid`` (organized depth-camera
    clouds mark missing pixels with NaN; dropping them is then the intent).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file" if not p.exists() else f"{p}: not a regular file")
    ext = p.suffix.lower()
    if ext not in CLOUD_EXTS:
        raise InputError(f"{p}: unsupported point-cloud format {ext!r} (use {', '.join(CLOUD_EXTS)})")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror}") from None
    if ext in cloudfiles.XYZ_COLUMNS:
        pts, _skipped = cloudfiles.read_xyz(data, ext, str(p), skip_bad_rows)
    elif ext == ".ply":
        pts = cloudfiles.read_ply(data, str(p))
    elif ext == ".pcd":
        pts = cloudfiles.read_pcd(data, str(p))
    else:
        pts = cloudfiles.read_las(data, str(p))
    if pts.shape[0] == 0:
        raise InputError(f"{p}: no points (N = 0)")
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
        raise InputError(f"{p}: no such file" if not p.exists() else f"{p}: not a regular file")
    if p.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
        raise InputError(f"{p}: not a PNG file")
    _check_intrinsics(str(p), fx, fy, cx, cy, depth_scale)
    o3d = _o3d()
    with quiet_native():
        img = o3d.io.read_image(str(p))
    arr = np.asarray(img)
    if arr.size == 0 or arr.ndim not in (2, 3) or arr.dtype == object:  # open3d's empty image: a 0-d object array
        raise InputError(f"{p}: not a readable depth image (a corrupt or truncated PNG?)")
    if arr.ndim != 2:
        raise InputError(f"{p}: expected a single-channel depth image, got {arr.shape[2]} channels")
    if arr.dtype != np.uint16:
        raise InputError(f"{p}: expected a 16-bit depth PNG, got {arr.dtype}")
    h, w = arr.shape
    if not (0 <= cx <= w and 0 <= cy <= h):
        raise InputError(f"{p}: the principal point ({cx:g}, {cy:g}) lies outside the {w} x {h} image "
                         "(wrong camera file?)")
    if not (arr > 0).any():
        raise InputError(f"{p}: no valid depth pixels (all 0)")
    intr = o3d.camera.PinholeCameraIntrinsic(w, h, fx, fy, cx, cy)
    pc = o3d.geometry.PointCloud.create_from_depth_image(
        img, intr, depth_scale=depth_scale, depth_trunc=1e9 if max_depth is None else max_depth,
        project_valid_depth_only=True
    )
    what = str(p) if max_depth is None else f"{p} (depth <= {max_depth:g} m)"
    return check_points(np.asarray(pc.points), what)


def _check_intrinsics(what: str, fx, fy, cx, cy, depth_scale) -> None:
    vals = dict(fx=fx, fy=fy, cx=cx, cy=cy, depth_scale=depth_scale)
    if not all(math.isfinite(v) for v in vals.values()):
        raise InputError(f"{what}: camera intrinsics must be finite, got {vals}")
    if fx <= 0 or fy <= 0 or depth_scale <= 0:
        raise InputError(f"{what}: fx, fy and depth_scale must be positive, got fx={fx:g} fy={fy:g} "
                         f"depth_scale={depth_scale:g}")


def read_tum_camera(path: str | os.PathLike) -> dict:
    """camera.txt as in ../shared/data/tum_rgbd: '#' comments, then 'fx fy cx cy [depth_scale ...]'."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such camera file")
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read the camera file ({exc})") from None
    for line in text.splitlines():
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
        _check_intrinsics(str(p), **cam)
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
    if ext == 0:
        return pts[:1]  # every point the same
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
WEIGHT_SUM_TOL = 1e-6  # |sum of weights - 1| a .gmm may have: 9 digits a weight, K <= 128 rows, with room


def check_gmm(w: np.ndarray, mu: np.ndarray, cov: np.ndarray, what: str) -> None:
    """A map that `load` accepts and `save` writes: K >= 1 components, finite means, covariances
    symmetric positive definite ((K, 3, 3), or (K, 3) variances > 0), weights >= 0 summing to 1
    within WEIGHT_SUM_TOL. Raises InputError naming ``what``."""
    w, mu, cov = np.asarray(w, np.float64), np.asarray(mu, np.float64), np.asarray(cov, np.float64)
    k = w.shape[0] if w.ndim == 1 else 0
    if k < 1 or mu.shape != (k, 3) or cov.shape not in ((k, 3), (k, 3, 3)):
        raise InputError(f"{what}: expected K >= 1 components with weights (K,), means (K, 3) and covariances; got "
                         f"{w.shape}, {mu.shape}, {cov.shape}")
    if not (np.isfinite(w).all() and np.isfinite(mu).all() and np.isfinite(cov).all()):
        raise InputError(f"{what}: NaN or inf in the map")
    if cov.ndim == 3:
        if not np.allclose(cov, cov.transpose(0, 2, 1), rtol=1e-6, atol=1e-12):
            raise InputError(f"{what}: a covariance is not symmetric")
        bad = (np.linalg.eigvalsh(cov) <= 0).any(axis=1)
    else:
        bad = (cov <= 0).any(axis=1)
    if bad.any():
        i = int(np.nonzero(bad)[0][0])
        raise InputError(f"{what}: the covariance of component {i} (row {i + 1}) is not positive definite")
    if np.any(w < 0):
        raise InputError(f"{what}: a weight is negative (component {int(np.argmin(w))})")
    if abs(w.sum() - 1.0) > WEIGHT_SUM_TOL:
        raise InputError(f"{what}: the weights sum to {w.sum():.9g}, not 1 (within {WEIGHT_SUM_TOL:g})")


def gmm_text(p: Params) -> str:
    """gira3d-style CSV: one row per component: mean (3), covariance (9, row-major), weight.
    A map that :func:`read_gmm_full` would refuse is refused here (InputError): save never writes
    a file that load does not take back."""
    check_gmm(p.pi, p.mu, p.var, "the map to save")
    k = p.k
    cov = np.zeros((k, 9))
    cov[:, 0], cov[:, 4], cov[:, 8] = p.var[:, 0], p.var[:, 1], p.var[:, 2]
    rows = np.hstack([p.mu, cov, p.pi[:, None]])
    return "\n".join(",".join(f"{v:.9g}" for v in row) for row in rows) + "\n"


def write_gmm(path: str | os.PathLike, p: Params) -> None:
    """A .gmm map (:func:`gmm_text`), written to a temporary file and renamed, so a failure leaves no
    half-written map."""
    atomic_write(path, gmm_text(p))


def read_gmm_full(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Any .gmm (full covariances allowed): weights (K,), means (K,3), covariances (K,3,3)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    try:
        rows = np.loadtxt(p, delimiter=",", ndmin=2)
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a .gmm file (not text)") from None
    except ValueError as exc:
        raise InputError(f"{p}: not a .gmm file ({exc})") from None
    if rows.ndim != 2 or rows.shape[0] == 0 or rows.shape[1] != 13:
        raise InputError(f"{p}: expected rows of 13 values (mean 3, covariance 9, weight), got {rows.shape}")
    cov = rows[:, 3:12].reshape(-1, 3, 3)
    check_gmm(rows[:, 12], rows[:, :3], cov, str(p))
    return rows[:, 12].copy(), rows[:, :3].copy(), cov


def read_gmm(path: str | os.PathLike) -> Params:
    """A diagonal-covariance .gmm (what GAME writes); full covariances are an error here."""
    w, mu, cov = read_gmm_full(path)
    off = cov - cov * np.eye(3)
    if np.any(np.abs(off) > 1e-12 * np.abs(cov).max()):
        raise InputError(f"{path}: the map has full covariances; GAME's maps are diagonal")
    return Params(pi=w, mu=mu, var=np.stack([cov[:, 0, 0], cov[:, 1, 1], cov[:, 2, 2]], axis=1))


def json_safe(obj, where: str = "") -> tuple[object, dict]:
    """``obj`` with every non-finite float replaced by None, and {where: "nan" | "inf" | "-inf"} of those
    replaced (JSON has no NaN; a report says which values were not finite instead)."""
    bad: dict[str, str] = {}

    def walk(o, at):
        if isinstance(o, dict):
            return {k: walk(v, f"{at}.{k}" if at else str(k)) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [walk(v, f"{at}[{i}]") for i, v in enumerate(o)]
        if isinstance(o, (float, np.floating)) and not math.isfinite(float(o)):
            bad[at] = str(float(o))
            return None
        if isinstance(o, np.generic):
            return o.item()
        return o

    return walk(obj, where), bad


def json_text(obj) -> str:
    """Strict JSON (never NaN or Infinity): non-finite values become null, and a dict gains
    ``non_finite`` naming them."""
    import json

    clean, bad = json_safe(obj)
    if bad:
        if not isinstance(clean, dict):
            clean = {"values": clean}
        clean["non_finite"] = {"why": "JSON has no NaN or infinity: these values are null", "values": bad}
    return json.dumps(clean, indent=2, allow_nan=False) + "\n"


def write_json(path: str | os.PathLike, obj) -> None:
    """A JSON report, written atomically."""
    atomic_write(path, json_text(obj))


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name one file: the same real path (symlinks followed), or the same inode."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet)
        return False


def check_not_input(target: str | os.PathLike, inputs=()) -> None:
    """Refuse an output that is one of the command's inputs (the same file by real path or inode,
    whatever the spelling or the symlinks), so that no command ever overwrites what it reads."""
    t = Path(target)
    for src in inputs:
        if src and _same_file(t, Path(src)):
            raise InputError(f"{t}: is an input of this command ({src}); refusing to overwrite it")


def check_target(path: str | os.PathLike) -> Path:
    """Refuse, before any work, an output that could not be written: an existing directory, an
    existing read-only file, a folder that cannot be created or written (probed with a temporary
    file). A symlink is checked, and later written, at its target. Returns the path."""
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p}: is a directory; give a file name")
    real = Path(os.path.realpath(p))
    if real.exists():
        if not real.is_file():
            raise InputError(f"{p}: exists and is not a regular file")
        if not os.stat(real).st_mode & 0o222 or not os.access(real, os.W_OK):
            raise InputError(f"{p}: is read-only; refusing to replace it")
    parent = real.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{p}: cannot create it: {parent} is not a folder")
    try:
        fd, tmp = tempfile.mkstemp(dir=parent, prefix=".game-probe.")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise InputError(f"{p}: cannot write in {parent}: {exc.strerror}") from None
    return p


def check_dir_target(path: str | os.PathLike) -> Path:
    """An output folder: it may exist (as a folder) or be creatable, and must be writable."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{p}: exists and is not a folder")
    check_target(p / ".game-probe")
    return p


@contextlib.contextmanager
def signals_held():
    """Hold SIGINT, SIGTERM and SIGHUP (delivered when the block ends): the renames that publish a
    batch of outputs are not cut in half by a signal."""
    import signal

    sigs = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    except (AttributeError, ValueError, OSError):  # no such call here, or not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


class Outputs:
    """Several output files written all-or-nothing: each is staged as a temporary file beside its
    target, and only when every one has been staged are they renamed into place; a failure, Ctrl-C,
    SIGTERM or SIGHUP before that removes the temporaries and leaves every previous output untouched.

    Use as ``with Outputs([a, b], inputs=[src]) as out: out.text(a, ...); out.file(b, writer)``;
    targets are checked (:func:`check_target`, and against ``inputs``: :func:`check_not_input`) on
    construction, i.e. before the work that produces them. An output given through a symlink is
    written to the link's target; the link stays.
    """

    def __init__(self, targets, inputs=()):
        self.targets = [Path(t) for t in targets if t]
        seen = set()
        for t in self.targets:
            key = os.path.realpath(t)
            if key in seen:
                raise InputError(f"{t}: given as two outputs")
            seen.add(key)
            check_not_input(t, inputs)
            check_target(t)
        self.staged: list[tuple[Path, Path]] = []

    def _tmp(self, target: Path) -> Path:
        real = Path(os.path.realpath(target))
        real.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=real.parent, prefix=f".{real.name}.", suffix=real.suffix)
        os.close(fd)
        self.staged.append((Path(tmp), target))
        return Path(tmp)

    def text(self, target, text: str | bytes) -> None:
        tmp = self._tmp(Path(target))
        tmp.write_bytes(text if isinstance(text, bytes) else text.encode())

    def file(self, target, writer) -> None:
        """``writer(tmp_path)`` writes the file (e.g. a plot) to the temporary path given."""
        writer(self._tmp(Path(target)))

    def commit(self) -> list[str]:
        umask = os.umask(0)
        os.umask(umask)
        for tmp, _target in self.staged:
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        with signals_held():
            for tmp, target in self.staged:
                os.replace(tmp, os.path.realpath(target))
        done = [str(t) for _, t in self.staged]
        self.staged = []
        return done

    def discard(self) -> None:
        for tmp, _ in self.staged:
            tmp.unlink(missing_ok=True)
        self.staged = []

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            self.discard()
        return False


def atomic_write(path: str | os.PathLike, text: str | bytes) -> None:
    """One file written to a temporary beside it and renamed (through a symlink: to its target)."""
    p = Path(os.path.realpath(path))
    p.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(text, bytes) else "w"
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.")
    try:
        with os.fdopen(fd, mode) as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        with signals_held():
            os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
