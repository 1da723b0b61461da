"""Design-time studies behind the choices in spec.json (``game calibrate``).

1. ``g_frac`` in spec.json, the reset value of g's fractional length, is Eq. 10
   applied to every unrounded g the IP sees in the EM passes of a run.
2. The run-time rule the PS uses for each pass (fixed.choose_g_frac) was picked by
   comparing the final log-likelihood of the maps each rule produces against the
   float reference: :func:`study_g_rules`.
3. The point grid (docs/numerics.md section 1): the paper's Eq. 10 over all coordinates with one
   step for all axes, the finest step that clips nothing (one for all axes), and that step per
   axis (the spec's rule), each against float and against float with that grid's variance floor:
   :func:`study_grid`.
4. RStd's fraction and the A shift (docs/numerics.md sections 2, 3): the final log-likelihood for
   several f_rstd, each with the PS's A_SHIFT rule and with a fixed shift of sh_A_max: :func:`study_rstd`.
5. The variance floor of UpdateParam (docs/numerics.md section 8): RStd's floor, one cell's
   quantisation noise, none: :func:`study_floor`.
6. Far points (every g rounded to 0; docs/numerics.md section 4): dropped as in the paper, or sent
   to the component nearest in sigma by the L1 (the spec's) or L2 distance: :func:`study_far`.
7. The convergence stop's tolerance (docs/numerics.md section 13): passes and final log-likelihood
   against the full schedule for several tolerances, and EM without K-means: :func:`study_stop`.
"""

from __future__ import annotations

import numpy as np

from ..core import fixed, float_ref, ip
from ..core.quant import Grid, choose_fl
from ..core.spec import preset, preset_variant

RULES = ("preset", "peak", "sigma1-eq10", "sigma1")


def g_real(pr, z: np.ndarray, params: ip.FixedParams) -> np.ndarray:
    """Unrounded g values (real units) for points z: A * Phi / 2^(f_A - a + f_Phi)."""
    amp = ip.amplitude(pr, params)
    lut = ip._lut_padded(pr.name)
    d = z[:, None, :] - (params.mu[None, :, :] << pr.sh_mu)  # EM mode: KM_SHIFT plays no part
    a = np.minimum(ip.rshift_round(np.abs(d) * params.rstd[None], pr.sh_u), pr.u_max)
    phi = lut[a >> pr.sh_lut]
    p1 = ip.rshift_round(phi[:, :, 0] * phi[:, :, 1], pr.bw_phi)
    big = ip.rshift_round(p1 * phi[:, :, 2], pr.bw_phi)
    return (amp[None, :] * big).astype(np.float64) * 2.0 ** (-(ip.a_frac(pr, params) + pr.f_Phi))


def calibrate_g(points_m: np.ndarray, k: int, preset_name: str, n_sample: int = 4000, seed: int = 0,
                km_iters: int = 10, em_iters: int = 25) -> dict:
    """Eq. 10 choice of g's fractional length over all (point, component) g values of a run."""
    pr = preset(preset_name)
    res = fixed.fit(points_m, k, preset_name, km_iters=km_iters, em_iters=em_iters,
                    keep_stats=True, track_ll=False, g_rule="preset")
    z = res.grid.quantize_points(points_m)
    rng = np.random.default_rng(seed)
    idx = rng.choice(z.shape[0], size=min(n_sample, z.shape[0]), replace=False)
    vals = []
    for alg, hw in zip(res.algs, res.params_hw, strict=True):
        if alg == "em":
            g = g_real(pr, z[idx], hw)
            vals.append(g[g > 0])
    allv = np.concatenate(vals)
    fl = choose_fl(allv, pr.bw_g, signed=False, candidates=range(0, 64))
    return {"preset": pr.name, "k": k, "g_frac_eq10": fl, "g_frac_spec": pr.f_g, "values": int(allv.size),
            "g_max": float(allv.max()), "g_median": float(np.median(allv))}


def study_g_rules(points_m: np.ndarray, k: int, preset_name: str, km_iters: int = 10,
                  em_iters: int = 25) -> dict:
    """Final mean log-likelihood minus the float reference's, for each g_frac rule."""
    ref = float_ref.fit(points_m, k, km_iters, em_iters, track_ll=False)
    ll_ref = float_ref.loglik(points_m, ref.params)
    out = {"preset": preset_name, "k": k, "n_points": int(points_m.shape[0]), "float_loglik": ll_ref}
    for rule in RULES:
        res = fixed.fit(points_m, k, preset_name, km_iters, em_iters, track_ll=False, g_rule=rule)
        out[rule] = {"dloglik": float_ref.loglik(points_m, res.params) - ll_ref, "dropped": res.dropped[-1]}
    return out


GRIDS = ("eq10", "common", "per-axis")


def make_grid(points_m: np.ndarray, bw: int, rule: str) -> Grid:
    """The grid of a cloud under one of the rules of :func:`study_grid` ("per-axis" is the spec's)."""
    x = np.asarray(points_m, np.float64)
    if rule == "per-axis":
        return Grid.fit(x, bw)
    if rule == "common":
        return Grid.fit(x, bw, shift_max=0)
    if rule == "eq10":  # the paper: Eq. 10 over all 3N coordinates, mid-range offset, one step
        offset = 0.5 * (x.min(axis=0) + x.max(axis=0))
        fl = choose_fl(x - offset, bw, signed=True)
        return Grid(offset=tuple(float(v) for v in offset), fl=(fl, fl, fl), bw=bw)
    raise ValueError(f"grid rule must be one of {GRIDS}, not {rule!r}")


def study_grid(points_m: np.ndarray, k: int, preset_name: str, km_iters: int = 10, em_iters: int = 25) -> dict:
    """Final mean log-likelihood of the fixed-point map under each grid rule, minus the float
    reference's and minus float's with that grid's variance floor (fixed.yardstick_floor_m)."""
    pr = preset(preset_name)
    ref = float_ref.fit(points_m, k, km_iters, em_iters, track_ll=False)
    ll_ref = float_ref.loglik(points_m, ref.params)
    out = {"preset": pr.name, "k": k, "n_points": int(points_m.shape[0]), "float_loglik": ll_ref}
    for rule in GRIDS:
        g = make_grid(points_m, pr.bw_z, rule)
        res = fixed.fit(points_m, k, pr.name, km_iters, em_iters, track_ll=False, grid=g)
        ll = float_ref.loglik(points_m, res.params)
        at_floor = float_ref.fit(points_m, k, km_iters, em_iters, track_ll=False,
                                 floor=fixed.yardstick_floor_m(pr, g))
        ll_floor = float_ref.loglik(points_m, at_floor.params)
        out[rule] = {"fl": list(g.fl), "saturated": g.saturated(points_m), "loglik": ll, "dloglik": ll - ll_ref,
                     "float_at_floor_loglik": ll_floor, "d_floor": ll - ll_floor, "dropped": res.dropped[-1]}
    return out


def study_rstd(points_m: np.ndarray, k: int, preset_name: str, f_rstds, km_iters: int = 10,
               em_iters: int = 25) -> dict:
    """Final mean log-likelihood minus float's (and the points dropped in the last pass) for each
    RStd fraction in ``f_rstds`` (spec.preset_variant), with the A_SHIFT rule and, where the preset
    has an A shift, with the fixed shift sh_A_max."""
    base = preset(preset_name)
    ref = float_ref.fit(points_m, k, km_iters, em_iters, track_ll=False)
    ll_ref = float_ref.loglik(points_m, ref.params)
    out = {"preset": base.name, "k": k, "n_points": int(points_m.shape[0]), "float_loglik": ll_ref,
           "spec_f_rstd": base.f_rstd, "rows": []}
    for f in f_rstds:
        pr = preset_variant(base.name, f)
        for rule in fixed.A_RULES if pr.sh_A_max else ("smallest",):
            res = fixed.fit(points_m, k, pr, km_iters, em_iters, track_ll=False, a_rule=rule)
            out["rows"].append({"f_rstd": f, "sigma_min_units": pr.sigma_min, "a_rule": rule,
                                "dloglik": float_ref.loglik(points_m, res.params) - ll_ref,
                                "dropped": res.dropped[-1]})
    return out


def study_floor(points_m: np.ndarray, k: int, preset_name: str, km_iters: int = 10, em_iters: int = 25) -> dict:
    """Final mean log-likelihood minus float's and minus float's at the grid's floor, for each
    fixed.FLOOR_RULES rule."""
    pr = preset(preset_name)
    ref = float_ref.fit(points_m, k, km_iters, em_iters, track_ll=False)
    ll_ref = float_ref.loglik(points_m, ref.params)
    grid = Grid.fit(points_m, pr.bw_z)
    at_floor = float_ref.fit(points_m, k, km_iters, em_iters, track_ll=False, floor=fixed.yardstick_floor_m(pr, grid))
    ll_floor = float_ref.loglik(points_m, at_floor.params)
    out = {"preset": pr.name, "k": k, "n_points": int(points_m.shape[0]), "float_loglik": ll_ref,
           "float_at_floor_loglik": ll_floor}
    for rule in fixed.FLOOR_RULES:
        res = fixed.fit(points_m, k, pr.name, km_iters, em_iters, track_ll=False, floor_rule=rule)
        ll = float_ref.loglik(points_m, res.params)
        out[rule] = {"dloglik": ll - ll_ref, "d_floor": ll - ll_floor, "dropped": res.dropped[-1]}
    return out


STOP_TOLS = (0.003, 0.01, 0.03)
LL_TOLS = (0.001, 0.003)  # nats per pass: the change of the float log-likelihood, the ideal IP signal


def study_stop(points_m: np.ndarray, k: int, preset_name: str, km_iters: int = 10, em_iters: int = 25,
               tols=STOP_TOLS) -> dict:
    """The full schedule's final mean log-likelihood, then per tolerance the passes the stop runs and
    its final log-likelihood minus the schedule's; and EM alone from the equal-interval means
    (no K-means, up to km_iters + em_iters EM passes) with the default tolerance; and, from the full
    run's per-pass float log-likelihood, where a stop on its change (below each of LL_TOLS nats per
    pass, what an IP log-likelihood accumulator would give at best) would have ended. ``preset_name``
    exp1 is the float reference."""
    from ..core import converge

    pr = preset(preset_name)

    def fit(km, em, tol, track_ll=False):
        if pr.is_float:
            return float_ref.fit(points_m, k, km, em, tol=tol, track_ll=track_ll)
        return fixed.fit(points_m, k, pr.name, km, em, tol=tol, track_ll=track_ll)

    full = fit(km_iters, em_iters, None, track_ll=True)
    ll_full = float_ref.loglik(points_m, full.params)
    out = {"preset": pr.name, "k": k, "n_points": int(points_m.shape[0]), "schedule": [km_iters, em_iters],
           "schedule_loglik": ll_full, "rows": []}
    runs = [(km_iters, em_iters, t, "K-means + EM") for t in tols]
    runs.append((0, km_iters + em_iters, converge.DEFAULT_TOL, "EM alone"))
    for km, em, tol, what in runs:
        res = fit(km, em, tol)
        out["rows"].append({"tol": tol, "schedule": what, "passes": len(res.algs), "km_passes": res.algs.count("km"),
                            "stopped": res.stop["stopped"],
                            "dloglik": float_ref.loglik(points_m, res.params) - ll_full})
    ll = full.loglik
    for t in LL_TOLS:
        em_pair = [i for i in range(1, len(ll)) if full.algs[i - 1] == full.algs[i] == "em"]
        i = next((i for i in em_pair if abs(ll[i] - ll[i - 1]) < t), len(ll) - 1)
        out["rows"].append({"tol": t, "schedule": "K-means + EM, loglik change", "passes": i + 1, "km_passes": km_iters,
                            "stopped": "converged" if i < len(ll) - 1 else "schedule", "dloglik": ll[i] - ll[-1]})
    return out


STUDIES = ("g_frac", "rules", "grid", "floor", "rstd", "far", "stop")


def run(kind: str, points_m: np.ndarray, k: int, presets, label: str, em_iters: int = 25, f_rstd=None):
    """`game calibrate`: yields (line, record) per preset (per RStd fraction for "rstd") of the study ``kind``."""
    n = points_m.shape[0]
    for name in presets:
        head = f"{label} N={n} K={k} {name}"
        if kind == "grid":
            r = study_grid(points_m, k, name, em_iters=em_iters)
            yield (f"{head}: final loglik - float / - float at the grid's floor ("
                   + ", ".join(f"{g} fl={tuple(r[g]['fl'])} sat={r[g]['saturated']} {r[g]['dloglik']:+.3f} / "
                               f"{r[g]['d_floor']:+.3f}" for g in GRIDS) + ")"), r
        elif kind == "floor":
            r = study_floor(points_m, k, name, em_iters=em_iters)
            yield (f"{head}: final loglik - float / - float at the grid's floor ("
                   + ", ".join(f"{f} {r[f]['dloglik']:+.3f} / {r[f]['d_floor']:+.3f}" for f in fixed.FLOOR_RULES)
                   + ")"), r
        elif kind == "rstd":
            r = study_rstd(points_m, k, name, f_rstd or [preset(name).f_rstd], em_iters=em_iters)
            for row in r["rows"]:
                yield (f"{head} f_rstd={row['f_rstd']}{' (spec)' if row['f_rstd'] == r['spec_f_rstd'] else ''} "
                       f"sigma_min={row['sigma_min_units']:.3g} units, A shift {row['a_rule']}: final loglik - float "
                       f"{row['dloglik']:+.3f}, dropped {row['dropped']}"), row
        elif kind == "far":
            r = study_far(points_m, k, name, em_iters=em_iters)
            yield (f"{head}: final loglik - float (far points in the last pass) ("
                   + ", ".join(f"{rule} {r[rule]['dloglik']:+.3f} ({r[rule]['far']})" for rule in FAR_RULES) + ")"), r
        elif kind == "stop":
            r = study_stop(points_m, k, name, em_iters=em_iters)
            yield (f"{head}: schedule {sum(r['schedule'])} passes, loglik {r['schedule_loglik']:.4f}; stop ("
                   + ", ".join(f"{row['schedule']} tol {row['tol']:g}: {row['passes']} passes {row['dloglik']:+.4f}"
                               for row in r["rows"]) + ")"), r
        elif kind == "rules":
            r = study_g_rules(points_m, k, name, em_iters=em_iters)
            yield (f"{head}: final loglik - float (" + ", ".join(f"{rule} {r[rule]['dloglik']:+.3f}" for rule in RULES)
                   + ")"), r
        elif kind == "g_frac":
            r = calibrate_g(points_m, k, name, em_iters=em_iters)
            yield (f"{name}: g_frac by Eq. 10 = {r['g_frac_eq10']} (spec: {r['g_frac_spec']}), {r['values']} values, "
                   f"median g {r['g_median']:.3g}, max {r['g_max']:.3g}"), r
        else:
            raise ValueError(f"study must be one of {STUDIES}, not {kind!r}")


FAR_RULES = ("drop", "l1", "l2")


def _far_pass(pr, z, hw, alg: str, rule: str):
    """One pass with a far-point rule: "l1" the IP's (sum of table indices), "drop" the paper's datapath
    (r = 0), "l2" the Gaussian exponent's sum of |u|^2 at the bin centres (what a wider ROM would give)."""
    if alg == "km" or rule == "l1":
        return ip.run_pass(pr, z, hw, alg)
    z = np.asarray(z, np.int64)
    eta, rho, tau = np.zeros(hw.k, np.int64), np.zeros((hw.k, 3), np.int64), np.zeros((hw.k, 3), np.int64)
    far_n = 0
    amp = ip.amplitude(pr, hw)
    for s in range(0, z.shape[0], ip.CHUNK):
        zc = z[s:s + ip.CHUNK]
        g = ip.calprob_em(pr, zc, hw, amp)
        r, dm = ip.allocate_em(pr, g)
        if rule == "l2" and dm.any():
            d = zc[dm][:, None, :] - (hw.mu[None] << pr.sh_mu)
            a = np.minimum(ip.rshift_round(np.abs(d) * hw.rstd[None], pr.sh_u), pr.u_max)
            c = (np.minimum(a >> pr.sh_lut, pr.lut_size - 1) + 0.5).astype(np.float64)
            # sum of squared bin centres, scaled below the dead marker (3 * 511.5^2 / 512 < 2^11 - 1)
            far = np.where(hw.w[None] > 0, (c * c).sum(axis=2) / 512.0, pr.l_dead)
            r, _ = ip.allocate_em(pr, g, far)
        far_n += int(dm.sum())
        e, rh, t = ip.collect(pr, zc, r)
        eta, rho, tau = eta + e, rho + rh, tau + t
    return ip.Stats(eta=eta, rho=rho, tau=tau, dropped=far_n, points=int(z.shape[0]))


def study_far(points_m: np.ndarray, k: int, preset_name: str, km_iters: int = 10, em_iters: int = 25) -> dict:
    """Final mean log-likelihood minus float's (and the far points of the last pass) for each far-point
    rule of FAR_RULES (docs/numerics.md section 4)."""
    pr = preset(preset_name)
    ref = float_ref.fit(points_m, k, km_iters, em_iters, track_ll=False)
    ll_ref = float_ref.loglik(points_m, ref.params)
    out = {"preset": pr.name, "k": k, "n_points": int(points_m.shape[0]), "float_loglik": ll_ref}
    for rule in FAR_RULES:
        res = fixed.fit(points_m, k, pr.name, km_iters, em_iters, track_ll=False,
                        pass_fn=lambda z, hw, alg, rule=rule: _far_pass(pr, z, hw, alg, rule))
        out[rule] = {"dloglik": float_ref.loglik(points_m, res.params) - ll_ref, "far": res.dropped[-1]}
    return out
