"""`make bench`: frame time (N ~ 90K, K = 128, 10 K-means + 25 EM passes) of the
fixed-point model and the float reference against scikit-learn on the same points,
measured in the same run; medians of several repeats and ratios between them."""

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

    from . import fixed, float_ref, scenes
    from .quant import Grid

    pts = scenes.depth_camera_room()  # unfiltered: ~300K points
    n = int(pts.shape[0])
    p = float_ref.kmeans_params(float_ref.initial_means(pts, k))
    pr = fixed.preset("exp5")
    grid = Grid.fit(pts, pr.bw_z)
    z = grid.quantize_points(pts)
    hw = fixed.quantize_params(pr, float_ref.kmeans_params(float_ref.initial_means(z.astype(float), k)))
    out = {"n_points": n, "k": k, "n_x_k_float64_mib": n * k * 8 / 2**20}
    for name, fn in (("float_ref_em_pass", lambda: float_ref.em_stats(pts, p)),
                     ("fixed_exp5_em_pass", lambda: fixed.run_pass(pr, z, hw, "em"))):
        tracemalloc.start()
        fn()
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        out[name + "_peak_mib"] = peak / 2**20
    print(f"memory: one EM pass at N={n}, K={k}: float_ref peak {out['float_ref_em_pass_peak_mib']:.0f} MiB, "
          f"fixed peak {out['fixed_exp5_em_pass_peak_mib']:.0f} MiB "
          f"(an N x K float64 array would be {out['n_x_k_float64_mib']:.0f} MiB)", flush=True)
    return out


def run_bench(args) -> int:
    from sklearn.cluster import KMeans
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture

    from . import fixed, float_ref, scenes
    from .io import write_json

    pts = scenes.room(args.n)
    k, km, em = args.k, args.km_iters, args.em_iters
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
        ts = _time(fn, args.repeats)
        rows[name] = {"median_s": statistics.median(ts), "runs_s": ts}
        print(f"{name:12s} median {rows[name]['median_s']:7.2f} s per frame  (runs: "
              + ", ".join(f"{t:.2f}" for t in ts) + ")", flush=True)
    base = rows["sklearn"]["median_s"]
    for name in rows:
        rows[name]["ratio_vs_sklearn"] = rows[name]["median_s"] / base
    print(f"\nframe: N={pts.shape[0]} K={k} passes {km} K-means + {em} EM; ratios to scikit-learn (same run):")
    for name, r in rows.items():
        print(f"  {name:12s} {r['ratio_vs_sklearn']:6.2f} x")
    mem = _memory(k)
    report = {"memory": mem, "n_points": int(pts.shape[0]), "k": k, "km_iters": km, "em_iters": em,
              "repeats": args.repeats, "machine": platform.platform(), "cpu_count": __import__("os").cpu_count(),
              "numpy": np.__version__, "results": rows}
    write_json(args.out, report)
    print(f"wrote {args.out}")
    return 0
