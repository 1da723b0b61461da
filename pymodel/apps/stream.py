"""`game stream`: one map per depth frame of a sequence, each frame's EM warm-started from the
previous frame's map (docs/results.md, "Streaming").

Frame 0 (and every ``cold_every``-th frame when asked) is a cold start: Algorithm 3 with K-means,
stopped early by pymodel.core.converge. Every other frame starts EM from the previous map, no
K-means, and stops the same way. Components the previous map left empty (weight 0; an empty
component never gets a point again, so a stream would lose them for good) are re-seeded before the
frame from the new frame's points (:func:`reseed`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import float_ref
from ..core.errors import InputError
from ..core.update import Params


def list_frames(source: str | Path) -> list[Path]:
    """The depth images of a sequence: a folder's ``*.png`` in name order, or a TUM list file
    (``associations.txt``: ``ts rgb ts depth`` per line; ``depth.txt``: ``ts depth``), paths
    relative to the file's folder, in file order. Raises InputError."""
    src = Path(source)
    if src.is_dir():
        frames = sorted(p for p in src.iterdir() if p.suffix.lower() == ".png" and p.is_file())
        if not frames:
            raise InputError(f"{src}: no .png depth images in this folder")
        return frames
    if not src.is_file():
        raise InputError(f"{src}: no such folder or file")
    frames = []
    for i, raw in enumerate(src.read_text(errors="replace").splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tok = line.split()
        if len(tok) == 2:
            name = tok[1]
        elif len(tok) == 4:
            name = tok[3] if "depth" in tok[3] or "depth" not in tok[1] else tok[1]
        else:
            raise InputError(f"{src}:{i}: expected 'timestamp depth.png' or 'timestamp rgb.png timestamp depth.png', "
                             f"got {len(tok)} fields")
        frames.append(src.parent / name)
    if not frames:
        raise InputError(f"{src}: no frames listed")
    missing = [p for p in frames if not p.is_file()]
    if missing:
        raise InputError(f"{src}: {len(missing)} listed frame(s) do not exist, the first {missing[0]}")
    return frames


def reseed(prev: Params, points: np.ndarray) -> tuple[Params, int]:
    """The previous map with its empty components re-seeded from the new frame's points: the r-th of
    R empty components takes the point at index floor((r + 1/2) N / R) as its mean (equal intervals,
    as Algorithm 3 seeds its K-means), the median variance of the live components per axis, and the
    smallest live weight; weights are renormalised. Returns (parameters, R). Without a live
    component there is nothing to take a size from: the caller cold-starts instead."""
    dead = np.flatnonzero(prev.pi <= 0)
    if dead.size == 0:
        return prev.copy(), 0
    live = prev.pi > 0
    p = prev.copy()
    n = points.shape[0]
    idx = ((np.arange(dead.size) + 0.5) * n / dead.size).astype(np.int64)
    p.mu[dead] = points[np.minimum(idx, n - 1)]
    p.var[dead] = np.median(prev.var[live], axis=0)
    p.pi[dead] = prev.pi[live].min()
    p.pi /= p.pi.sum()
    return p, int(dead.size)


@dataclass
class StreamSettings:
    """What `game stream` depends on besides the frames (its options)."""

    k: int
    n: int | None = None
    backend: str = "fixed"
    preset: str | None = None
    tol: float | None = None  # warm frames; None: pymodel.core.converge.STREAM_TOL (cold frames: DEFAULT_TOL)
    km_iters: int = 10  # cold starts: K-means passes at most
    em_iters: int = 25  # EM passes at most, every frame
    cold_every: int = 0  # a cold start every this many frames (0: frame 0 only)
    max_depth: float | None = None
    sim: str = "verilator"
    k_max: int | None = None
    rtl_frames: int | None = None  # backend rtl: only the first this many frames on the RTL, the rest on the model
    clock_mhz: float = 250.0
    compare_cold: bool = False  # also map every frame cold with the full schedule (model), for the report


@dataclass
class FrameResult:
    name: str
    n_points: int
    cold: bool
    reseeded: int
    passes: int
    km_passes: int
    em_passes: int
    stopped: str
    loglik: float  # the map's mean log-likelihood on the frame's points (float64, PS-side evaluation)
    dropped: int  # points the last pass dropped (fixed and rtl)
    live: int
    on_rtl: bool = False
    cycles: list[int] = field(default_factory=list)  # per pass, rtl only
    mismatches: int = 0
    cold_loglik: float | None = None  # compare_cold: the full cold schedule's map on the same points
    params: Params | None = None

    def record(self) -> dict:
        d = {k: v for k, v in self.__dict__.items() if k != "params"}
        d["cycles_total"] = int(sum(self.cycles)) if self.cycles else None
        return d


def frame_tol(s: StreamSettings, warm: bool = True) -> float:
    """The stop's tolerance: warm frames ``s.tol`` (default converge.STREAM_TOL), cold frames
    converge.DEFAULT_TOL (a cold start is a single frame's fit)."""
    from ..core import converge

    if not warm:
        return converge.DEFAULT_TOL
    return converge.STREAM_TOL if s.tol is None else s.tol


def model_fit(pts: np.ndarray, s: StreamSettings, start: Params | None):
    """One frame's map on the models (float reference or bit-exact fixed point): a cold start
    (``start`` None) or EM from ``start``."""
    from ..core import fixed

    km = s.km_iters if start is None else 0
    tol = frame_tol(s, start is not None)
    if s.backend == "float":
        return float_ref.fit(pts, s.k, km, s.em_iters, tol=tol, track_ll=False, start=start)
    return fixed.fit(pts, s.k, s.preset, km, s.em_iters, tol=tol, track_ll=False, start=start)


def cold_reference(pts: np.ndarray, s: StreamSettings) -> float:
    """The log-likelihood of the frame's map from the full cold schedule (K-means then EM, every
    pass, no stop) on the model of the stream's backend: what a warm frame is compared with."""
    from ..core import fixed

    if s.backend == "float":
        res = float_ref.fit(pts, s.k, s.km_iters, s.em_iters, track_ll=False)
    else:
        res = fixed.fit(pts, s.k, s.preset, s.km_iters, s.em_iters, track_ll=False)
    return float_ref.loglik(pts, res.params)


def frame_clouds(frames: list[Path], camera: dict, n: int | None, max_depth: float | None = None):
    """(name, cloud) per frame, read when asked for: camera frame, voxel-filtered to about ``n`` points."""
    from .io import depth_to_cloud, voxel_downsample_to

    for f in frames:
        pts = depth_to_cloud(f, camera["fx"], camera["fy"], camera["cx"], camera["cy"], camera["depth_scale"],
                             max_depth)
        yield f.name, (pts if n is None else voxel_downsample_to(pts, n))


def run(clouds, s: StreamSettings, progress=None, rtl_fit=None) -> list[FrameResult]:
    """Map every (name, cloud) in order; ``progress(frame_result)`` after each frame. Backend rtl: the frames on
    the RTL go to ``rtl_fit(points, settings, start)`` (pymodel.mapping gives it: apps do not reach
    the co-simulation). Raises InputError for a bad frame and RuntimeError if a co-simulated pass
    differs from the model."""
    if s.backend == "rtl" and rtl_fit is None:
        raise ValueError("backend rtl needs rtl_fit")
    out: list[FrameResult] = []
    prev: Params | None = None
    for i, (name, pts) in enumerate(clouds):
        cold = prev is None or (s.cold_every > 0 and i % s.cold_every == 0) or not np.any(prev.pi > 0)
        start, nseed = (None, 0) if cold else reseed(prev, pts)
        on_rtl = s.backend == "rtl" and (s.rtl_frames is None or i < s.rtl_frames)
        res = rtl_fit(pts, s, start) if on_rtl else model_fit(pts, s, start)
        hw = getattr(res, "hw", None) or {}
        fr = FrameResult(name=name, n_points=int(pts.shape[0]), cold=cold, reseeded=nseed, passes=len(res.algs),
                         km_passes=res.algs.count("km"), em_passes=res.algs.count("em"), stopped=res.stop["stopped"],
                         loglik=float_ref.loglik(pts, res.params), dropped=int(res.dropped[-1]),
                         live=int((res.params.pi > 0).sum()), on_rtl=on_rtl, cycles=list(hw.get("cycles", [])),
                         mismatches=int(hw.get("mismatches", 0)), params=res.params)
        if s.compare_cold:
            fr.cold_loglik = cold_reference(pts, s)
        out.append(fr)
        prev = res.params
        if progress:
            progress(fr)
    return out


def _spread(v: list[float]) -> dict | None:
    return {"mean": float(np.mean(v)), "min": float(np.min(v)), "max": float(np.max(v))} if v else None


def summary(frames: list[FrameResult]) -> dict:
    """Passes per frame over the sequence, over the warm frames alone, and why frames stopped."""
    warm = [f for f in frames if not f.cold]
    stops: dict[str, int] = {}
    for f in frames:
        stops[f.stopped] = stops.get(f.stopped, 0) + 1
    return {
        "frames": len(frames), "cold_frames": len(frames) - len(warm),
        "passes_mean": float(np.mean([f.passes for f in frames])),
        "passes_mean_warm": float(np.mean([f.passes for f in warm])) if warm else None,
        "passes_max_warm": max((f.passes for f in warm), default=None),
        "loglik_mean": float(np.mean([f.loglik for f in frames])),
        "reseeded_total": int(sum(f.reseeded for f in frames)),
        "loglik_minus_cold": _spread([f.loglik - f.cold_loglik for f in frames if f.cold_loglik is not None]),
        "stopped": stops,
        "rtl_frames": sum(f.on_rtl for f in frames),
        "mismatches": int(sum(f.mismatches for f in frames)),
    }


def plot(path, frames: list[FrameResult], title: str) -> None:
    """Passes per frame (cold starts marked) and the map's log-likelihood per frame."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import save_png

    x = np.arange(len(frames))
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    cols = ["tab:red" if f.cold else "tab:blue" for f in frames]
    a.bar(x, [f.passes for f in frames], color=cols)
    a.set_ylabel("passes")
    a.set_title("passes per frame (red: cold start with K-means, blue: warm start)")
    b.plot(x, [f.loglik for f in frames], ".-")
    b.set_ylabel("mean log-likelihood")
    b.set_xlabel("frame")
    fig.suptitle(title)
    fig.tight_layout()
    save_png(fig, path)
