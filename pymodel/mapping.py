"""Build a map from a cloud with any backend, and its report: what `game fit` does, as functions.

Backends: ``float`` (the float64 reference, pymodel.core.float_ref), ``fixed`` (the bit-exact model,
pymodel.core.fixed) and ``rtl`` (every pass on the RTL in co-simulation, pymodel.hw.cosim). This is
the one module that reaches every layer (core, apps for inputs, hw for the RTL); the CLI calls it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .core import float_ref, spec
from .core.errors import InputError

BACKENDS = ("float", "fixed", "rtl")
SIMS = ("verilator", "icarus")
MAX_ITERS = 10_000  # per phase: the PS's loop bound (a pass at N = 90K is 0.36 ms on the IP, minutes in models)


def check_int(v, what: str, lo: int | None = None) -> int:
    """``v`` as an int: a Python or numpy integer, not a bool or a float (InputError naming ``what``)."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        raise InputError(f"{what} must be an integer, got {v!r} ({type(v).__name__})")
    if lo is not None and v < lo:
        raise InputError(f"{what} must be >= {lo}, got {v}")
    return int(v)


N_TOLERANCE = 0.1  # --n: the voxel filter must land within 10 % of the count asked for


def load_points(input_path: str | None = None, scene: str | None = None, n: int | None = None, seed: int = 0,
                camera: str | None = None, drop_invalid: bool = False, max_depth: float | None = None,
                skip_bad_rows: bool = False) -> np.ndarray:
    """The cloud to map, (N, 3) metres: a named scene, a point-cloud file, or a depth PNG with its
    camera file; voxel-filtered to about ``n`` points when given (a cloud with at most ``n`` points is
    used as it is; a count the voxel filter cannot come within 10 % of is an error). Raises InputError."""
    from .apps import io, scenes

    if n is not None and n < 1:
        raise InputError(f"--n must be at least 1, got {n}")
    if max_depth is not None and not (max_depth > 0 and np.isfinite(max_depth)):
        raise InputError(f"--max-depth must be a positive depth in metres, got {max_depth}")
    if scene:
        pts = scenes.load_scene(scene, n_target=n, seed=seed, max_depth=max_depth)
    else:
        path = Path(input_path)
        if path.suffix.lower() == ".png":
            if not camera:
                raise InputError(f"{path}: a depth PNG needs --camera camera.txt (fx fy cx cy depth_scale)")
            cam = io.read_tum_camera(camera)
            pts = io.depth_to_cloud(path, cam["fx"], cam["fy"], cam["cx"], cam["cy"], cam["depth_scale"], max_depth)
        else:
            if max_depth is not None:
                raise InputError("--max-depth applies to depth images (.png with --camera), not to point clouds")
            pts = io.load_cloud(path, drop_invalid=drop_invalid, skip_bad_rows=skip_bad_rows)
        if n is not None:
            pts = filter_to(pts, n)
    return io.check_points(pts)


def filter_to(pts: np.ndarray, n: int) -> np.ndarray:
    """Voxel-filter a cloud to about ``n`` points (a cloud of at most n is returned as it is); a count
    the voxel filter cannot come within 10 % of is an InputError."""
    from .apps import io

    if n < 1:
        raise InputError(f"--n must be at least 1, got {n}")
    before = pts.shape[0]
    pts = io.voxel_downsample_to(pts, n)
    if before > n and abs(pts.shape[0] - n) > N_TOLERANCE * n:
        raise InputError(f"--n {n}: the voxel filter cannot bring this cloud of {before} points within "
                         f"{N_TOLERANCE:.0%} of {n} points; ask for more")
    return pts


@dataclass
class FitSettings:
    """Everything a fit depends on besides the points (the CLI's options of `game fit`)."""

    k: int
    backend: str = "fixed"
    preset: str | None = None
    km_iters: int = 10
    em_iters: int = 25
    tol: float | None = None
    init: str = "interval"
    seed: int = 0
    var_floor: float | None = None
    sim: str = "verilator"
    k_max: int | None = None
    clock_mhz: float = 250.0

    def validate(self, n_points: int, cli: bool = False) -> None:
        """Raise InputError with a one-line message for anything of the wrong type or out of range.
        The message names the Python parameter (``k``, ``tol``), or with ``cli`` the flag (``--k``)."""
        def name(param: str) -> str:
            return "--" + param.replace("_", "-") if cli else param

        for param in ("k", "km_iters", "em_iters", "seed"):
            check_int(getattr(self, param), name(param))
        for param in ("tol", "var_floor", "clock_mhz"):
            v = getattr(self, param)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating))):
                raise InputError(f"{name(param)} must be a number, got {v!r}")
        if self.k_max is not None:
            check_int(self.k_max, name("k_max"))
        kmax = spec.k_max()
        if self.backend not in BACKENDS:
            raise InputError(f"{name('backend')} must be one of {', '.join(BACKENDS)}, got {self.backend!r}")
        if not 1 <= self.k <= kmax:
            raise InputError(f"{name('k')} must be in 1..{kmax}, got {self.k}")
        if n_points > spec.n_max():
            raise InputError(f"N = {n_points} exceeds the supported maximum {spec.n_max()} (filter with "
                             f"{name('n')})")
        if self.k > n_points:
            raise InputError(f"K = {self.k} exceeds the number of points N = {n_points}")
        for param in ("km_iters", "em_iters"):
            if not 0 <= getattr(self, param) <= MAX_ITERS:
                raise InputError(f"{name(param)} must be in 0..{MAX_ITERS}, got {getattr(self, param)}")
        if self.km_iters + self.em_iters == 0:
            raise InputError(f"nothing to do: {name('km_iters')} and {name('em_iters')} are both 0")
        if self.seed < 0:
            raise InputError(f"{name('seed')} must be >= 0, got {self.seed}")
        if self.init not in float_ref.INITS:
            raise InputError(f"{name('init')} must be one of {', '.join(float_ref.INITS)}, got {self.init!r}")
        if self.tol is not None and not (self.tol > 0 and np.isfinite(self.tol)):
            raise InputError(f"{name('tol')} must be a positive parameter change (docs/numerics.md section 13), "
                             f"got {self.tol}")
        if not (self.clock_mhz > 0 and np.isfinite(self.clock_mhz)):
            raise InputError(f"{name('clock_mhz')} must be a positive frequency, got {self.clock_mhz}")
        if self.var_floor is not None:
            if not (self.var_floor > 0 and np.isfinite(self.var_floor)):
                raise InputError(f"{name('var_floor')} must be a positive variance in m^2, got {self.var_floor}")
            if self.backend == "rtl":
                raise InputError(f"{name('var_floor')} applies to the float and fixed backends (the RTL's PS uses "
                                 "the grid's floor)")
        if self.sim not in SIMS:
            raise InputError(f"{name('sim')} must be one of {', '.join(SIMS)}, got {self.sim!r}")
        if self.preset is not None and not isinstance(self.preset, str):
            raise InputError(f"{name('preset')} must be a preset name (exp1..exp6), got {self.preset!r}")
        pr = spec.preset(self.preset)
        if self.backend in ("fixed", "rtl") and pr.is_float:
            raise InputError(f"preset {pr.name} is the float preset; use {name('backend')} float")
        if self.backend == "float" and self.preset is not None and not pr.is_float:
            raise InputError(f"{name('preset')} {pr.name} is a fixed-point preset; it does not apply to "
                             f"{name('backend')} float")
        if self.backend == "rtl" and self.k_max is not None and not self.k <= self.k_max <= kmax:
            raise InputError(f"{name('k_max')} must be in K..{kmax} (K = {self.k}), got {self.k_max}")
        if self.backend != "rtl" and self.k_max is not None:
            raise InputError(f"{name('k_max')} applies to {name('backend')} rtl only")

    @property
    def preset_name(self) -> str:
        return "exp1" if self.backend == "float" else spec.preset(self.preset).name


def fit(points: np.ndarray, s: FitSettings, progress=None):
    """Run Algorithm 3 on ``points`` with the settings' backend; returns the backend's fit result
    (``params`` in metres, per-pass ``loglik``, ``dropped``, ``empty``; fixed and rtl: ``grid``,
    ``extra``; rtl: ``hw``). Raises InputError for bad settings, RuntimeError if the co-simulation
    fails or a pass differs from the model."""
    from .core import fixed

    s.validate(points.shape[0])
    if s.backend == "float":
        return float_ref.fit(points, s.k, s.km_iters, s.em_iters, tol=s.tol, init=s.init, seed=s.seed,
                             progress=progress, floor=s.var_floor or 0.0)
    if s.backend == "rtl":
        from .hw import cosim

        return cosim.fit(points, s.k, s.preset, s.km_iters, s.em_iters, tol=s.tol, init=s.init, seed=s.seed,
                         sim=s.sim, k_max=s.k_max, progress=progress)
    return fixed.fit(points, s.k, s.preset, s.km_iters, s.em_iters, tol=s.tol, init=s.init, seed=s.seed,
                     progress=progress, var_floor=s.var_floor)


def report(res, points: np.ndarray, s: FitSettings, source: str, wall_s: float) -> dict:
    """The JSON report of a fit (README: what `game fit --report` writes)."""
    out = {
        "backend": s.backend,
        "preset": s.preset_name,
        "input": source,
        "n_points": int(points.shape[0]),
        "k": s.k,
        "passes": {"km": res.algs.count("km"), "em": res.algs.count("em")},
        "stopped": res.stop.get("stopped"),
        "tol": s.tol,
        "algs": res.algs,
        "param_change": [c if np.isfinite(c) else None for c in res.change],
        "loglik": res.loglik,
        "final_loglik": res.loglik[-1],
        "dropped_points": res.dropped,
        "empty_components": res.empty,
        "live_components": int((res.params.pi > 0).sum()),
        "reg_covar_m2": float_ref.REG_COVAR,
        "wall_s": round(wall_s, 3),
    }
    if s.backend == "float":
        out.update(var_floor_m2=[s.var_floor or 0.0] * 3, warnings=[])
    else:
        out.update(grid=res.grid.as_dict(), z_saturated=res.extra["z_saturated"],
                   grid_health=res.extra["grid_health"], var_floor_m2=res.extra["var_floor_m2"],
                   warnings=res.extra["warnings"])
    if s.backend == "rtl":
        out["rtl"] = rtl_report(res.hw, s.clock_mhz)
    return out


def rtl_report(hw: dict, clock_mhz: float) -> dict:
    """The co-simulation's part of a fit report: cycles, fps, the bit-exact check, wall times."""
    from .hw import cosim

    return {
        "sim": hw["sim"], "k_max": hw["k_max"], "data_width": hw["data_width"],
        "cycles_per_pass": hw["cycles"], "cycles_total": int(sum(hw["cycles"])),
        "bit_exact": {"checked_passes": len(hw["cycles"]) if hw["checked"] else 0,
                      "mismatches": hw["mismatches"]},
        "fps": cosim.frame_time(hw["cycles"], hw["n"], clock_mhz),
        "wall_s": {k: round(v, 3) if isinstance(v, float) else v for k, v in hw["wall_s"].items()},
    }


def fit_with_report(points: np.ndarray, s: FitSettings, source: str, progress=None):
    """fit() and report() together: (result, report)."""
    t0 = time.perf_counter()
    res = fit(points, s, progress)
    return res, report(res, points, s, source, time.perf_counter() - t0)


def stream(clouds, s, progress=None):
    """`game stream`'s maps: pymodel.apps.stream.run with every frame's settings checked (InputError)
    and, for --backend rtl, the frames on the RTL co-simulated (pymodel.hw.cosim; every pass checked
    bit-exact)."""
    from .apps import stream as st

    def fit_settings(n_points: int, warm: bool) -> FitSettings:
        f = FitSettings(k=s.k, backend=s.backend, preset=s.preset, km_iters=0 if warm else s.km_iters,
                        em_iters=s.em_iters, tol=st.frame_tol(s, warm), sim=s.sim, k_max=s.k_max,
                        clock_mhz=s.clock_mhz)
        f.validate(n_points)
        return f

    def checked(gen):
        for name, pts in gen:
            try:
                fit_settings(pts.shape[0], warm=False)
            except InputError as exc:
                raise InputError(f"frame {name}: {exc}") from None
            yield name, pts

    def rtl_fit(pts, _s, start):
        from .hw import cosim

        f = fit_settings(pts.shape[0], warm=start is not None)
        return cosim.fit(pts, f.k, f.preset, f.km_iters, f.em_iters, tol=f.tol, sim=f.sim, k_max=f.k_max,
                         track_ll=False, start=start)

    return st.run(checked(clouds), s, progress, rtl_fit)


def stream_report(frames, s, source: str) -> dict:
    """`game stream`'s JSON report: the settings, per frame (passes, cycles on the RTL,
    log-likelihood, dropped, re-seeded, why it stopped) and the summary; with RTL frames the frame
    rate from their cycles (pymodel.hw.cosim.stream_rate)."""
    from .apps import stream as st

    recs = [f.record() for f in frames]
    out = {"backend": s.backend, "preset": "exp1" if s.backend == "float" else spec.preset(s.preset).name,
           "input": source, "k": s.k, "n_target": s.n, "tol": st.frame_tol(s), "tol_cold": st.frame_tol(s, False),
           "km_iters": s.km_iters,
           "em_iters": s.em_iters, "cold_every": s.cold_every, "max_depth_m": s.max_depth,
           "summary": st.summary(frames), "frames": recs, "fps": None}
    if s.backend == "rtl":
        from .hw import cosim

        out["fps"] = cosim.stream_rate(recs, s.k, s.clock_mhz)
    return out


def stream_fps_table(reports: list[dict]) -> dict:
    """`game fps --stream`'s table from stream reports (backend rtl): passes, the bit-exact check and the
    frame rates over all frames and over the warm ones, beside the cold 35-pass schedule at the same
    cycles per pass."""
    lines = ["| N (target) | K | frames | on the RTL (mismatches) | passes per frame: all / warm (max) "
             "| IP fps: all / warm | system fps (PS model): all / warm | IP fps, cold schedule |",
             "|---:|---:|---:|---|---|---|---|---:|"]
    for r in reports:
        sm, f = r["summary"], r["fps"]
        c = f["pass_overhead_cycles"][-1]
        n_mean = float(np.mean([fr["n_points"] for fr in r["frames"]]))
        sched = r["km_iters"] + r["em_iters"]
        cold_fps = f["clock_mhz"] * 1e6 / (sched * (n_mean + 9 * r["k"] + c))
        w = f["warm"] or {"ip_fps": float("nan"), "system_fps": float("nan")}
        lines.append(f"| {r['n_target']} | {r['k']} | {sm['frames']} | {sm['rtl_frames']} ({sm['mismatches']}) "
                     f"| {sm['passes_mean']:.2f} / {sm['passes_mean_warm'] or float('nan'):.2f} "
                     f"({sm['passes_max_warm']}) | {f['all']['ip_fps']:.0f} / {w['ip_fps']:.0f} "
                     f"| {f['all']['system_fps']:.0f} / {w['system_fps']:.0f} | {cold_fps:.0f} |")
    clock = reports[0]["fps"]["clock_mhz"] if reports else 250.0
    lines += ["", f"At {clock:g} MHz; cycles: {reports[0]['fps']['cycles_rule'] if reports else ''}. "
              f"The cold schedule: {reports[0]['km_iters'] if reports else 10} K-means + "
              f"{reports[0]['em_iters'] if reports else 25} EM passes per frame at the same cycles per pass."]
    return {"table": "\n".join(lines), "streams": reports}
