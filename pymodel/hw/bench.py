"""`make bench`: frame time (N ~ 90K, K = 128, 10 K-means + 25 EM passes) of the
fixed-point model and the float reference against scikit-learn on the same points, and of the
full-frame co-simulation on Verilator (the RTL with the Python PS, every pass checked), measured
in the same run; medians of several repeats and ratios between them, and where the co-simulation's
time goes (the simulator alone, measured by running the same DUT with Python idle)."""

from __future__ import annotations

import platform
import statistics
import time
import warnings

import numpy as np


def _time(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def _memory(k: int) -> dict:
    """Peak traced memory of one EM pass at N ~ 300K: bounded by the chunk, not by N x K."""
    import tracemalloc

    from ..apps import scenes
    from ..core import fixed, float_ref, ip
    from ..core.quant import Grid

    pts = scenes.depth_camera_room()  # unfiltered: ~300K points
    n = int(pts.shape[0])
    p = float_ref.kmeans_params(float_ref.initial_means(pts, k))
    pr = fixed.preset("exp5")
    grid = Grid.fit(pts, pr.bw_z)
    z = grid.quantize_points(pts)
    hw = fixed.quantize_params(pr, float_ref.kmeans_params(float_ref.initial_means(z.astype(float), k)))
    out = {"n_points": n, "k": k, "n_x_k_float64_mib": n * k * 8 / 2**20}
    for name, fn in (("float_ref_em_pass", lambda: float_ref.em_stats(pts, p)),
                     ("fixed_exp5_em_pass", lambda: ip.run_pass(pr, z, hw, "em"))):
        tracemalloc.start()
        fn()
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        out[name + "_peak_mib"] = peak / 2**20
    print(f"memory: one EM pass at N={n}, K={k}: float_ref peak {out['float_ref_em_pass_peak_mib']:.0f} MiB, "
          f"fixed peak {out['fixed_exp5_em_pass_peak_mib']:.0f} MiB "
          f"(an N x K float64 array would be {out['n_x_k_float64_mib']:.0f} MiB)", flush=True)
    return out


def python_share(hw_passes_s: float, cycles: int, idle_rate: float) -> tuple[float, str]:
    """Python's share of the frame's hardware time: that time less the simulator's alone (the frame's
    cycles at the rate the simulator ran with Python idle), and its text for the report. The two are
    separate timings: when the second exceeds the first, the share is below what this machine's noise
    resolves, and the text says so instead of printing a negative time."""
    share = hw_passes_s - cycles / idle_rate
    if share >= 0:
        return share, f"Python PS during passes {share:.1f} s"
    return share, (f"Python PS during passes not resolved (the idle run simulated {idle_rate / 1e3:.1f}K "
                   f"cycles/s, the frame {cycles / hw_passes_s / 1e3:.1f}K: their difference, {share:.1f} s, "
                   "is noise)")


def _cosim(pts, k, km, em, repeats, rows) -> dict:
    from . import cosim

    t = time.perf_counter()
    cosim.fit(pts[:2000], min(k, 8), "exp5", 1, 1, sim="verilator", k_max=128, track_ll=False)  # build, once
    build_s = time.perf_counter() - t
    runs = []
    for _ in range(repeats):
        res = cosim.fit(pts, k, "exp5", km, em, sim="verilator", k_max=128, track_ll=False)
        runs.append(res.hw)
    # the frame as its caller waits for it: the simulated frame, then the host's check of what is left
    walls = [r["wall_s"]["frame"] + r["wall_s"]["check_after_sim"] for r in runs]
    med = statistics.median(walls)
    r = runs[walls.index(sorted(walls)[len(walls) // 2])]
    w = r["wall_s"]
    cycles = sum(r["cycles"])
    idle_rate = w["idle_sim_cycles"] / w["idle_sim_s"]
    sim_only = cycles / idle_rate
    frame_rate = cycles / w["hw_passes"]
    py_share, py_text = python_share(w["hw_passes"], cycles, idle_rate)
    out = {"median_frame_s": med, "runs_s": walls, "first_build_and_warmup_s": build_s, "cycles_total": cycles,
           "split_s": {"hardware_passes": w["hw_passes"], "of_which_simulator_alone": sim_only,
                       "of_which_python_ps_and_registers": py_share,
                       "python_share_resolved": py_share >= 0,
                       "ps_between_passes": w["ps_other"], "model_check_in_host": w["model_check_host"],
                       "check_after_simulation": w["check_after_sim"]},
           "sim_cycles_per_s_python_idle": idle_rate, "sim_cycles_per_s_in_frame": frame_rate,
           "ratio_vs_fixed_model": med / rows["fixed_exp5"]["median_s"],
           "ratio_vs_sklearn": med / rows["sklearn"]["median_s"]}
    print(f"cosim (Verilator, K_MAX=128) median {med:7.2f} s per frame  (runs: " + ", ".join(f"{t:.2f}" for t in walls)
          + f"); {cycles} cycles: simulator alone ~{sim_only:.1f} s ({idle_rate / 1e3:.0f}K cycles/s with Python "
          f"idle), {py_text}, PS between passes {w['ps_other']:.1f} s; "
          f"{out['ratio_vs_fixed_model']:.2f} x the fixed-point model alone", flush=True)
    return out


def run_bench(n: int = 90_000, k: int = 128, km_iters: int = 10, em_iters: int = 25, repeats: int = 3,
              cosim: bool = True) -> dict:
    """The benchmark; prints as it goes and returns the report (``make bench`` writes it to out/bench.json)."""
    from sklearn.cluster import KMeans
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture

    from ..apps import scenes
    from ..core import fixed, float_ref

    pts = scenes.room(n)
    km, em = km_iters, em_iters
    mu0 = float_ref.initial_means(pts, k)

    def run_fixed():
        fixed.fit(pts, k, "exp5", km, em, track_ll=False)

    def run_float():
        float_ref.fit(pts, k, km, em, track_ll=False)

    def run_sklearn():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            kmn = KMeans(n_clusters=k, init=mu0, n_init=1, max_iter=km, tol=0.0, algorithm="lloyd").fit(pts)
            GaussianMixture(k, covariance_type="diag", max_iter=em, tol=0.0, means_init=kmn.cluster_centers_,
                            reg_covar=float_ref.REG_COVAR).fit(pts)

    rows = {}
    for name, fn in (("fixed_exp5", run_fixed), ("float_ref", run_float), ("sklearn", run_sklearn)):
        ts = _time(fn, repeats)
        rows[name] = {"median_s": statistics.median(ts), "runs_s": ts}
        print(f"{name:12s} median {rows[name]['median_s']:7.2f} s per frame  (runs: "
              + ", ".join(f"{t:.2f}" for t in ts) + ")", flush=True)
    base = rows["sklearn"]["median_s"]
    for name in rows:
        rows[name]["ratio_vs_sklearn"] = rows[name]["median_s"] / base
    print(f"\nframe: N={pts.shape[0]} K={k} passes {km} K-means + {em} EM; ratios to scikit-learn (same run):")
    for name, r in rows.items():
        print(f"  {name:12s} {r['ratio_vs_sklearn']:6.2f} x")
    cos = _cosim(pts, k, km, em, repeats, rows) if cosim else None
    mem = _memory(k)
    return {"cosim": cos, "memory": mem, "n_points": int(pts.shape[0]), "k": k, "km_iters": km, "em_iters": em,
            "repeats": repeats, "machine": platform.platform(), "cpu_count": __import__("os").cpu_count(),
            "numpy": np.__version__, "results": rows}
