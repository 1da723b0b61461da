"""The fixed-point system on the PS's side (docs/numerics.md sections 1, 2 and 8): UpdateParam on
the IP's integer statistics, the quantisation of the parameters and the pass settings (A_SHIFT,
G_SHIFT, KM_SHIFT), the grid's variance floor and health, and Algorithm 3's schedule with every pass
on the bit-exact model of the IP (pymodel.core.ip) or, through ``pass_fn``, on the RTL.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import float_ref
from .converge import Schedule
from .ip import CHUNK, FixedParams, Stats, a_frac, amp_products, amplitude, phi_lut, rshift_round, run_pass
from .quant import Grid, choose_fl, code_range, crowded_share, round_half_up
from .spec import Preset, preset
from .update import Params, update_params


def choose_a_shift(pr: Preset, params: FixedParams) -> int:
    """The PS's A_SHIFT: the smallest shift at which no live component's A saturates.

    A keeps its top bits where this pass's products are, not where the widest possible product
    would be: with 16-bit RStd a broad, light component's product is 30 orders of two below the
    bound, and a fixed shift rounded its A to 0 (every point then dropped)."""
    live = [v for v, w in zip(amp_products(params), params.w, strict=True) if w > 0]
    if not live:
        return pr.sh_A_max
    return max(0, min(pr.sh_A_max, max(live).bit_length() - pr.bw_A))



def stats_to_params(pr: Preset, st: Stats, prev: Params, reg_grid, floor_grid=None) -> tuple[Params, np.ndarray]:
    """UpdateParam on integer statistics; result in grid units (float64).

    ``reg_grid``: scikit-learn's reg_covar in grid units squared (per axis); ``floor_grid``: the
    variance floor, by default one cell's quantisation noise, 1/12 unit^2 (docs/numerics.md section 8)."""
    floor = FLOOR_RULES[FLOOR_RULE](pr) if floor_grid is None else floor_grid
    return update_params(
        st.eta, st.rho, st.tau * float(1 << pr.sh_tau), prev, unit=float(pr.r_one), reg=reg_grid, floor=floor
    )


A_RULES = ("smallest", "max")


def quantize_params(pr: Preset, p: Params, empty: np.ndarray | None = None,
                    g_rule: str = "sigma1", km_shift=(0, 0, 0), a_rule: str = "smallest") -> FixedParams:
    """Float parameters (grid units) -> parameter block codes and pass settings.

    mu: round(mu / 2^sh_mu), saturated; RStd: round(2^f_rstd / sigma) in [1, rstd_max];
    W: round(pi / max(pi) * w_max) in [1, w_max] for live components, 0 for empty ones;
    A_SHIFT: :func:`choose_a_shift` (``a_rule`` "max": sh_A_max, the fixed shift of a design
    without the register); g_frac: :func:`choose_g_frac`; KM_SHIFT: the grid's.
    """
    if empty is None:
        empty = p.pi <= 0
    lo, hi = code_range(pr.bw_mu, True)
    mu = np.clip(round_half_up(p.mu / float(1 << pr.sh_mu)), lo, hi).astype(np.int64)
    sigma = np.sqrt(np.maximum(p.var, 0.0))
    with np.errstate(divide="ignore"):
        rs = np.where(sigma > 0, 2.0**pr.f_rstd / np.where(sigma > 0, sigma, 1.0), np.inf)
    rstd = np.clip(round_half_up(np.minimum(rs, 2.0 * pr.rstd_max)), 1, pr.rstd_max).astype(np.int64)
    w = np.zeros(p.k, np.int64)
    live = ~np.asarray(empty, bool)
    if np.any(live):
        pmax = p.pi[live].max()
        w[live] = np.clip(round_half_up(p.pi[live] / pmax * pr.w_max), 1, pr.w_max).astype(np.int64)
    fp = FixedParams(mu=mu, rstd=rstd, w=w, km_shift=tuple(int(v) for v in km_shift))
    if a_rule not in A_RULES:
        raise ValueError(f"a_rule must be one of {A_RULES}, not {a_rule!r}")
    fp.a_shift = choose_a_shift(pr, fp) if a_rule == "smallest" else pr.sh_A_max
    fp.g_frac = choose_g_frac(pr, fp, g_rule)
    return fp


def g_frac_range(pr: Preset, fp: FixedParams | None = None) -> tuple[int, int]:
    """Legal g fractional lengths: the shift sh_g = f_A - a + f_Phi - g_frac stays in [0, bw_A + bw_Phi - 1]."""
    top = (pr.f_A - pr.sh_A_max if fp is None else a_frac(pr, fp)) + pr.f_Phi
    return top - (pr.bw_A + pr.bw_Phi - 1), top


def g_probe_values(pr: Preset, fp: FixedParams, u_probe: int) -> np.ndarray:
    """Real value of g that each live component gives a point at |u| = u_probe on every axis."""
    lut = phi_lut(pr.name)
    ph = int(lut[u_probe << pr.lut_index_frac]) if u_probe < pr.lut_size >> pr.lut_index_frac else 0
    big = int(rshift_round(rshift_round(ph * ph, pr.bw_phi) * ph, pr.bw_phi))
    amp = amplitude(pr, fp).astype(np.float64)
    vals = amp * big * 2.0 ** (-(a_frac(pr, fp) + pr.f_Phi))
    return vals[(fp.w > 0) & (vals > 0)]


def choose_g_frac(pr: Preset, fp: FixedParams, rule: str = "sigma1") -> int:
    """The PS's per-pass choice of g's fractional length (register G_SHIFT = f_A + f_Phi - g_frac).

    sigma1 (the spec's rule): Eq. 10 over the g each live component gives a point one
    standard deviation away on every axis, raised where needed so that none of those g rounds to 0
    (:func:`g_frac_cover`). sigma1-eq10: Eq. 10 alone (the rule before the raise; for `game
    calibrate --rules`). peak: the same at the centre. preset: the
    fixed value in spec.json (what a design without the register would use).
    """
    lo, hi = g_frac_range(pr, fp)
    if rule == "preset":
        return min(max(pr.f_g, lo), hi)
    u = {"sigma1": 1, "sigma1-eq10": 1, "peak": 0}[rule]
    vals = g_probe_values(pr, fp, u)
    if vals.size == 0:
        return min(max(pr.f_g, lo), hi)
    fl = choose_fl(vals, pr.bw_g, signed=False, candidates=range(lo, hi + 1))
    if rule == "sigma1":
        fl = max(fl, g_frac_cover(pr, fp))
    return min(max(fl, lo), hi)


def g_frac_cover(pr: Preset, fp: FixedParams) -> int:
    """The smallest g fraction at which no live component's g at |u| = 1 on every axis rounds to 0:
    with P_k = A_k * Phi(1,1,1) (exact integers), g = rnd(P_k, sh_g) >= 1 exactly when
    sh_g <= bitlen(P_k), so the fraction is f_A - a + f_Phi - bitlen(min_k P_k) (docs/numerics.md
    section 8). Eq. 10 alone weighs absolute errors, so where the live components' probes span more
    than g's 16 bits (16-bit RStd on a wide scan: 29 bits measured) it keeps the heavy, narrow ones
    and rounds the broad, light ones to 0, and their points go far."""
    lut = phi_lut(pr.name)
    ph = int(lut[1 << pr.lut_index_frac])
    big = int(rshift_round(rshift_round(ph * ph, pr.bw_phi) * ph, pr.bw_phi))
    probes = [int(a) * big for a, w in zip(amplitude(pr, fp), fp.w, strict=True) if w > 0 and a > 0]
    if not probes or big == 0:
        return g_frac_range(pr, fp)[0]
    return a_frac(pr, fp) + pr.f_Phi - min(probes).bit_length()


def km_fixed_params(pr: Preset, mu_grid: np.ndarray, km_shift=(0, 0, 0)) -> FixedParams:
    """K-means pass parameters: the means and KM_SHIFT; equal weights and unit RStd (unused by the K-means path)."""
    k = mu_grid.shape[0]
    p = Params(pi=np.full(k, 1.0 / k), mu=mu_grid, var=np.ones((k, 3)))
    return quantize_params(pr, p, km_shift=km_shift)


@dataclass
class FixedFit(float_ref.FitResult):
    grid: Grid | None = None
    stats: list[Stats] = field(default_factory=list)
    params_hw: list[FixedParams] = field(default_factory=list)


def to_metres(grid: Grid, p: Params) -> Params:
    return Params(pi=p.pi.copy(), mu=grid.from_grid(p.mu), var=p.var * grid.lsb_m**2)


def yardstick_floor_m(pr: Preset, grid: Grid) -> np.ndarray:
    """(3,) m^2 per axis: (sigma_min * LSB_j)^2, sigma_min = RStd's largest code (half a unit of an
    8-bit grid). The float reference run with this floor is the fair yardstick for an 8-bit-point
    preset (docs/numerics.md section 8): an 8-bit grid cannot resolve a surface thinner than that."""
    return (pr.sigma_min * grid.lsb_m) ** 2


# UpdateParam's variance floor in grid units^2 (docs/numerics.md section 8): the spec's rule, "cell12" (the
# quantisation noise of one grid cell), and the candidates it was measured against (game calibrate --floor)
FLOOR_RULES = {"cell12": lambda pr: 1.0 / 12.0, "rstd": lambda pr: pr.sigma_min**2, "none": lambda pr: 0.0}
FLOOR_RULE = "cell12"


# Grid health: a frame above either share gets a warning (report.json "warnings"; exit 2 with
# `game fit --strict`). Measured on every real scan in the regression and every TUM odometry frame:
# crowded 0.000, far below 0.1 % (docs/numerics.md section 1; the regression prints them).
WARN_CROWDED_SHARE = 0.05
WARN_FAR_SHARE = 0.01


def grid_health(z: np.ndarray, k: int, far_last: int) -> tuple[dict, list[str]]:
    """Shares of crowded and far points and the warnings they raise (docs/numerics.md section 1)."""
    n = z.shape[0]
    crowded = crowded_share(z, k)
    far = far_last / n
    warns = []
    if crowded > WARN_CROWDED_SHARE:
        warns.append(f"the grid is too coarse for this cloud: {100 * crowded:.1f} % of the points lie in grid "
                     f"cells holding more than N/K points each (crop the cloud, e.g. --max-depth, or use a "
                     f"16-bit-point preset)")
    if far > WARN_FAR_SHARE:
        warns.append(f"{100 * far:.1f} % of the points were far from every Gaussian in the last pass (every g "
                     f"rounded to 0): each went wholly to its nearest component, which covers it only coarsely")
    return {"crowded_share": crowded, "far_share": far}, warns


def fit(
    points_m: np.ndarray,
    k: int,
    preset_name: str | Preset | None = None,
    km_iters: int = 10,
    em_iters: int = 25,
    tol: float | None = None,
    reg: float = float_ref.REG_COVAR,
    chunk: int = CHUNK,
    keep_stats: bool = False,
    track_ll: bool = True,
    g_rule: str = "sigma1",
    init: str = "interval",
    seed: int = 0,
    progress=None,
    pass_fn=None,
    var_floor: float | None = None,
    grid: Grid | None = None,
    a_rule: str = "smallest",
    floor_rule: str = FLOOR_RULE,
    start: Params | None = None,
) -> FixedFit:
    """Algorithm 3 on the integer model, with the PS steps in float64.

    Returns the map in metres (``params``), the grid, and per pass: log-likelihood of the
    float map on the original points, empty components, dropped points (and, with
    ``keep_stats``, the Stats and the parameter codes the IP was given).
    ``pass_fn(z, hw, alg) -> Stats`` runs one pass instead of :func:`run_pass` (the co-simulation
    passes the RTL here; the schedule and every PS step stay this function's).
    ``var_floor`` (m^2): a floor of the user's, applied above the grid's own (``floor_rule``).
    ``grid``: use this grid instead of the spec's (:meth:`Grid.fit`); for the design studies of
    pymodel.apps.calibrate. Its KM_SHIFT must be within the preset's range. ``preset_name`` may also be
    a Preset (spec.preset_variant, for the same studies); ``a_rule``: see :func:`quantize_params`;
    ``floor_rule``: the grid's variance floor, "cell12" (the spec's: one cell's quantisation noise,
    1/12 unit^2), "rstd" (RStd's largest code, sigma_min^2) or "none" (reg_covar only), see :data:`FLOOR_RULES`.
    ``tol``: stop early (pymodel.core.converge; the iteration counts become maxima). ``start``: a map
    in metres to begin from (a warm start: the previous frame's map, with ``km_iters`` = 0) instead
    of ``init``; its components of weight 0 stay empty.
    """
    pr = preset_name if isinstance(preset_name, Preset) else preset(preset_name)
    if pr.is_float:
        raise ValueError("the float preset has no fixed-point model; use float_ref")
    x = np.asarray(points_m, np.float64)
    grid = grid or Grid.fit(x, pr.bw_z, pr.axis_shift_max)
    if grid.bw != pr.bw_z or max(grid.km_shift) > pr.axis_shift_max:
        raise ValueError(f"grid {grid} does not suit preset {pr.name}")
    z = grid.quantize_points(x)
    lsb2 = grid.lsb_m**2
    reg_grid = reg / lsb2
    if floor_rule not in FLOOR_RULES:
        raise ValueError(f"floor_rule must be one of {tuple(FLOOR_RULES)}, not {floor_rule!r}")
    floor_grid = np.maximum(FLOOR_RULES[floor_rule](pr), 0.0 if var_floor is None else var_floor / lsb2)
    ks = grid.km_shift
    if start is None:
        p = float_ref.initial_params(z.astype(np.float64), k, init, seed, km_iters)
    else:
        if start.k != k:
            raise ValueError(f"start has {start.k} components, not K = {k}")
        p = Params(pi=start.pi.copy(), mu=grid.to_grid(start.mu), var=start.var / lsb2)
    sched = Schedule(km_iters, em_iters, tol)
    first = sched.next_alg
    hw = km_fixed_params(pr, p.mu, ks) if first == "km" else quantize_params(pr, p, p.pi <= 0, g_rule, ks, a_rule)
    res = FixedFit(params=p, grid=grid)
    res.extra["z_saturated"] = grid.saturated(x)

    for alg in sched:
        st = pass_fn(z, hw, alg) if pass_fn else run_pass(pr, z, hw, alg, chunk)
        prev = p
        p, empty = stats_to_params(pr, st, p, reg_grid, floor_grid)
        sched.after(alg, prev, p)
        if keep_stats:
            res.stats.append(st)
            res.params_hw.append(hw)
        ll = float_ref.loglik(x, to_metres(grid, p)) if track_ll else float("nan")
        res.record(alg, ll, empty, st.dropped, progress, sched.change)
        nxt = sched.next_alg
        if nxt is None:
            break
        # the next pass: means only while K-means goes on, the full parameters for EM (Alg. 3)
        hw_next = km_fixed_params(pr, p.mu, ks) if nxt == "km" else quantize_params(pr, p, empty, g_rule, ks, a_rule)
        if nxt == alg and hw_next.same_as(hw):
            sched.repeated()
            if sched.next_alg == "em" and alg == "km":  # K-means settled: the first EM block
                hw_next = quantize_params(pr, p, empty, g_rule, ks, a_rule)
        hw = hw_next
    res.params = to_metres(grid, p)
    res.stop = sched.summary()
    res.extra["var_floor_m2"] = [float(v) for v in floor_grid * lsb2]
    res.extra["grid_health"], res.extra["warnings"] = grid_health(z, k, res.dropped[-1] if res.dropped else 0)
    return res
