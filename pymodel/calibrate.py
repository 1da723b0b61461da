"""Design-time studies behind the choices in spec.json (``game calibrate``).

1. ``g_frac`` in spec.json, the reset value of g's fractional length, is Eq. 10
   applied to every unrounded g the IP sees in the EM passes of a run.
2. The run-time rule the PS uses for each pass (fixed.choose_g_frac) was picked by
   comparing the final log-likelihood of the maps each rule produces against the
   float reference: :func:`study_g_rules`.
"""

from __future__ import annotations

import numpy as np

from . import fixed, float_ref
from .quant import choose_fl
from .spec import preset

RULES = ("preset", "peak", "sigma1")


def g_real(pr, z: np.ndarray, params: fixed.FixedParams) -> np.ndarray:
    """Unrounded g values (real units) for points z: A * Phi / 2^(f_A + f_Phi)."""
    amp = fixed.amplitude(pr, params)
    lut = fixed._lut_padded(pr.name)
    d = z[:, None, :] - (params.mu[None, :, :] << pr.sh_mu)
    a = np.minimum(fixed.rshift_round(np.abs(d) * params.rstd[None], pr.sh_u), pr.u_max)
    phi = lut[a >> pr.sh_lut]
    p1 = fixed.rshift_round(phi[:, :, 0] * phi[:, :, 1], pr.bw_phi)
    big = fixed.rshift_round(p1 * phi[:, :, 2], pr.bw_phi)
    return (amp[None, :] * big).astype(np.float64) * 2.0 ** (-(pr.f_A + pr.f_Phi))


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
