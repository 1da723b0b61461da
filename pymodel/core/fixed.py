"""Bit-exact integer model of the KmEM IP: the contract in docs/numerics.md.

Every function takes and returns int64 numpy arrays of the codes the RTL holds.
For each pass it yields exactly the integers the IP writes to DDR: eta, rho, tau
per component and the dropped-point count. Stage functions (calprob_*,
allocate_*, collect) are public so module testbenches can use them as scoreboards.

Shapes: z (N,3); mu, rstd (K,3); w (K,); g, r (N,K).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import float_ref
from .quant import Grid, choose_fl, code_range, crowded_share, round_half_up
from .spec import Preset, phi_lut, preset
from .update import Params, update_params

CHUNK = 4096
RECIP_NUM = (1 << 31) - 1  # q = floor(RECIP_NUM / s_t), s_t in [2^15, 2^16)


def rshift_round(x: np.ndarray, sh) -> np.ndarray:
    """Round-half-up right shift (x >= 0): (x + (2^sh >> 1)) >> sh; a scalar sh < 0 shifts left.

    ``sh`` may be an int or an int64 array broadcastable against ``x``.
    """
    x = np.asarray(x, np.int64)
    if np.isscalar(sh) or np.ndim(sh) == 0:
        sh = int(sh)
        if sh > 0:
            return (x + (1 << (sh - 1))) >> sh
        return x << (-sh)
    sh = np.asarray(sh, np.int64)
    if np.any(sh < 0):
        raise ValueError("array shifts must be >= 0")
    return (x + ((np.int64(1) << sh) >> 1)) >> sh


@dataclass
class FixedParams:
    """Parameter block codes for K components: mu (K,3) signed, rstd (K,3) and w (K,) unsigned,
    and the pass settings that go to registers with them (docs/registers.md)."""

    mu: np.ndarray
    rstd: np.ndarray
    w: np.ndarray
    g_frac: int | None = None  # fractional length of g for this pass (None: the preset's); G_SHIFT
    a_shift: int | None = None  # A_SHIFT (None: sh_A_max, which never saturates)
    km_shift: tuple[int, int, int] = (0, 0, 0)  # KM_SHIFT per axis (the grid's)

    @property
    def k(self) -> int:
        return int(self.w.shape[0])


@dataclass
class Stats:
    """Statistics block of one pass (the integers the IP writes)."""

    eta: np.ndarray  # (K,)
    rho: np.ndarray  # (K,3)
    tau: np.ndarray  # (K,3)
    dropped: int
    points: int

    def equal(self, other: "Stats") -> bool:
        return (
            np.array_equal(self.eta, other.eta)
            and np.array_equal(self.rho, other.rho)
            and np.array_equal(self.tau, other.tau)
            and self.dropped == other.dropped
            and self.points == other.points
        )

    def mismatches(self, other: "Stats") -> list[str]:
        """Human-readable differences: component, field, ours vs theirs."""
        out = []
        for name in ("eta", "rho", "tau"):
            a, b = getattr(self, name), getattr(other, name)
            for idx in zip(*np.nonzero(a != b), strict=True):
                sub = [int(i) for i in idx[1:]]
                out.append(f"component {int(idx[0])} {name}{sub or ''}: {a[idx]} != {b[idx]}")
        for name in ("dropped", "points"):
            if getattr(self, name) != getattr(other, name):
                out.append(f"{name}: {getattr(self, name)} != {getattr(other, name)}")
        return out


# ------------------------------------------------------------------ CalProb
def a_shift(pr: Preset, params: FixedParams) -> int:
    """The shift the IP applies to A: min(A_SHIFT, sh_A_max) (A_SHIFT None: sh_A_max)."""
    sh = pr.sh_A_max if params.a_shift is None else int(params.a_shift)
    return min(sh, pr.sh_A_max)


def a_frac(pr: Preset, params: FixedParams) -> int:
    """A's fractional length in this pass: f_A - the applied A shift."""
    return pr.f_A - a_shift(pr, params)


def amp_products(params: FixedParams) -> list[int]:
    """W_k * R_k0 * R_k1 * R_k2 exactly (Python integers: up to 64 bits for exp2)."""
    return [int(w) * int(r[0]) * int(r[1]) * int(r[2]) for w, r in zip(params.w, params.rstd, strict=True)]


def amplitude(pr: Preset, params: FixedParams) -> np.ndarray:
    """A_k = sat(round(W_k * R_k0 * R_k1 * R_k2 >> a), bw_A), a = min(A_SHIFT, sh_A_max). Constant over a pass."""
    sh = a_shift(pr, params)
    amax = (1 << pr.bw_A) - 1
    half = (1 << sh) >> 1
    return np.array([min((v + half) >> sh, amax) for v in amp_products(params)], dtype=np.int64)


def choose_a_shift(pr: Preset, params: FixedParams) -> int:
    """The PS's A_SHIFT: the smallest shift at which no live component's A saturates.

    A keeps its top bits where this pass's products are, not where the widest possible product
    would be: with 16-bit RStd a broad, light component's product is 30 orders of two below the
    bound, and a fixed shift rounded its A to 0 (every point then dropped)."""
    live = [v for v, w in zip(amp_products(params), params.w, strict=True) if w > 0]
    if not live:
        return pr.sh_A_max
    return max(0, min(pr.sh_A_max, max(live).bit_length() - pr.bw_A))


def calprob_em(pr: Preset, z: np.ndarray, params: FixedParams, amp: np.ndarray | None = None) -> np.ndarray:
    """g (C,K) for a chunk of points, EM mode."""
    if amp is None:
        amp = amplitude(pr, params)
    lut = _lut_padded(pr.name)
    d = z[:, None, :] - (params.mu[None, :, :] << pr.sh_mu)  # (C,K,3) signed bw_d
    p = np.abs(d) * params.rstd[None, :, :]  # |d| * RStd, fraction f_rstd
    a = np.minimum(rshift_round(p, pr.sh_u), pr.u_max)  # |u|, fraction f_u
    phi = lut[a >> pr.sh_lut]  # 0 beyond the table
    p1 = rshift_round(phi[:, :, 0] * phi[:, :, 1], pr.bw_phi)
    big_phi = rshift_round(p1 * phi[:, :, 2], pr.bw_phi)  # fraction f_Phi
    g = rshift_round(amp[None, :] * big_phi, g_shift(pr, params))
    return np.minimum(g, pr.g_max)


def g_shift(pr: Preset, params: FixedParams) -> int:
    """The G_SHIFT register value for a pass: sh_g = f_A - a + f_Phi - g_frac, in [0, sh_g_max]."""
    f_g = pr.f_g if params.g_frac is None else params.g_frac
    sh = a_frac(pr, params) + pr.f_Phi - f_g
    if not 0 <= sh <= pr.sh_g_max:
        raise ValueError(f"g_frac {f_g} gives G_SHIFT {sh}, outside 0..{pr.sh_g_max}")
    return sh


def pass_registers(pr: Preset, params: FixedParams, alg: str) -> dict[str, int]:
    """The pass settings as register values: G_SHIFT and A_SHIFT (EM; 0 in K-means, where they are
    unused) and KM_SHIFT (both modes; unused in EM), packed as docs/registers.md says."""
    em = alg == "em"
    sx, sy, sz = (int(v) for v in params.km_shift)
    # A_SHIFT as set, not as applied: the register holds what is written and the IP clamps it
    a_reg = pr.sh_A_max if params.a_shift is None else int(params.a_shift)
    return {"G_SHIFT": g_shift(pr, params) if em else 0, "A_SHIFT": a_reg if em else 0,
            "KM_SHIFT": sx | sy << 2 | sz << 4}


def calprob_km(pr: Preset, z: np.ndarray, mu: np.ndarray, km_shift=(0, 0, 0)) -> np.ndarray:
    """Squared distance D (C,K) = sum_j (z_j - mu_j << sh_mu)^2 << 2 s_j, K-means mode (exact).

    s_j = KM_SHIFT of axis j puts every axis in the finest axis' unit (docs/numerics.md section 5)."""
    d = z[:, None, :] - (mu[None, :, :] << pr.sh_mu)
    sh = 2 * np.asarray(km_shift, np.int64)
    return np.sum((d * d) << sh, axis=2)


_LUT_CACHE: dict[str, np.ndarray] = {}


def _lut_padded(name: str) -> np.ndarray:
    """phi LUT extended with zeros over every index |u| >> sh_lut can take."""
    if name not in _LUT_CACHE:
        pr = preset(name)
        full = np.zeros((pr.u_max >> pr.sh_lut) + 1, dtype=np.int64)
        full[: pr.lut_size] = phi_lut(name)
        _LUT_CACHE[name] = full
    return _LUT_CACHE[name]


# ------------------------------------------------------------------ AllocateResp
def reciprocal(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reciprocal unit: e = leading-one position of s, q = floor((2^31 - 1) / s_t) with
    s_t = s normalised to [2^15, 2^16); and the s = 0 mask (e = 0, q = 0 there)."""
    s = np.asarray(s, np.int64)
    zero = s == 0
    ss = np.where(zero, 1, s)
    e = np.frexp(ss.astype(np.float64))[1].astype(np.int64) - 1  # exact: s < 2^53
    st = np.where(e >= 15, ss >> np.maximum(e - 15, 0), ss << np.maximum(15 - e, 0))
    q = np.where(zero, 0, RECIP_NUM // st)  # [2^15, 2^16 - 1]
    return np.where(zero, 0, e), q, zero


def allocate_em(pr: Preset, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """r (C,K) and the dropped mask (C,) for s = 0. One reciprocal per point."""
    s = g.sum(axis=1)  # exact, < 2^bw_s
    e, q, dropped = reciprocal(s)
    sh = (16 + e - pr.bw_r)[:, None]
    r = np.minimum(rshift_round(g * q[:, None], sh), pr.r_one)
    return r, dropped


def allocate_km(pr: Preset, dist: np.ndarray) -> np.ndarray:
    """One-hot r (C,K): r_one at the nearest centre, ties to the lowest index."""
    lab = np.argmin(dist, axis=1)
    r = np.zeros(dist.shape, dtype=np.int64)
    r[np.arange(dist.shape[0]), lab] = pr.r_one
    return r


# ------------------------------------------------------------------ CollectStat
def collect(pr: Preset, z: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """eta (K,), rho (K,3), tau (K,3) of a chunk. The same in both modes."""
    eta = r.sum(axis=0)
    rho = r.T @ z
    z2 = z * z
    if pr.sh_tau == 0:
        tau = r.T @ z2
    else:
        tau = np.stack([((r * z2[:, d : d + 1]) >> pr.sh_tau).sum(axis=0) for d in range(3)], axis=1)
    return eta, rho, tau


def run_pass(pr: Preset, z: np.ndarray, params: FixedParams, alg: str, chunk: int = CHUNK) -> Stats:
    """One pass over all points, as the IP runs it: ALG = 'km' or 'em'."""
    if alg not in ("km", "em"):
        raise ValueError(f"alg must be 'km' or 'em', not {alg!r}")
    z = np.asarray(z, np.int64)
    k = params.k
    eta = np.zeros(k, np.int64)
    rho = np.zeros((k, 3), np.int64)
    tau = np.zeros((k, 3), np.int64)
    dropped = 0
    amp = amplitude(pr, params) if alg == "em" else None
    for s in range(0, z.shape[0], chunk):
        zc = z[s : s + chunk]
        if alg == "em":
            r, dm = allocate_em(pr, calprob_em(pr, zc, params, amp))
            dropped += int(dm.sum())
        else:
            r = allocate_km(pr, calprob_km(pr, zc, params.mu, params.km_shift))
        e, rh, t = collect(pr, zc, r)
        eta += e
        rho += rh
        tau += t
    return Stats(eta=eta, rho=rho, tau=tau, dropped=dropped, points=int(z.shape[0]))


# ------------------------------------------------------------------ PS side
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
    standard deviation away on every axis. peak: the same at the centre. preset: the
    fixed value in spec.json (what a design without the register would use).
    """
    lo, hi = g_frac_range(pr, fp)
    if rule == "preset":
        return min(max(pr.f_g, lo), hi)
    u = {"sigma1": 1, "peak": 0}[rule]
    vals = g_probe_values(pr, fp, u)
    if vals.size == 0:
        return min(max(pr.f_g, lo), hi)
    return choose_fl(vals, pr.bw_g, signed=False, candidates=range(lo, hi + 1))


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
# crowded 0.000, dropped below 0.1 % (docs/numerics.md section 1).
WARN_CROWDED_SHARE = 0.05
WARN_DROPPED_SHARE = 0.01


def grid_health(z: np.ndarray, k: int, dropped_last: int) -> tuple[dict, list[str]]:
    """Shares of crowded and dropped points and the warnings they raise (docs/numerics.md section 1)."""
    n = z.shape[0]
    crowded = crowded_share(z, k)
    dropped = dropped_last / n
    warns = []
    if crowded > WARN_CROWDED_SHARE:
        warns.append(f"the grid is too coarse for this cloud: {100 * crowded:.1f} % of the points lie in grid "
                     f"cells holding more than N/K points each (crop the cloud, e.g. --max-depth, or use a "
                     f"16-bit-point preset)")
    if dropped > WARN_DROPPED_SHARE:
        warns.append(f"{100 * dropped:.1f} % of the points were dropped in the last pass (far from every "
                     f"Gaussian at this g precision): the map does not cover them")
    return {"crowded_share": crowded, "dropped_share": dropped}, warns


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
    p = float_ref.initial_params(z.astype(np.float64), k, init, seed, km_iters)
    hw = km_fixed_params(pr, p.mu, ks) if km_iters else quantize_params(pr, p, g_rule=g_rule, km_shift=ks,
                                                                         a_rule=a_rule)
    res = FixedFit(params=p, grid=grid)
    res.extra["z_saturated"] = grid.saturated(x)

    for i, alg in enumerate(["km"] * km_iters + ["em"] * em_iters):
        st = pass_fn(z, hw, alg) if pass_fn else run_pass(pr, z, hw, alg, chunk)
        p, empty = stats_to_params(pr, st, p, reg_grid, floor_grid)
        if keep_stats:
            res.stats.append(st)
            res.params_hw.append(hw)
        ll = float_ref.loglik(x, to_metres(grid, p)) if track_ll else float("nan")
        res.record(alg, ll, empty, st.dropped, progress)
        if res.converged(tol):
            break
        # the next pass: means only while K-means goes on, the full parameters for EM (Alg. 3)
        hw = km_fixed_params(pr, p.mu, ks) if i + 1 < km_iters else quantize_params(pr, p, empty, g_rule, ks, a_rule)
    res.params = to_metres(grid, p)
    res.extra["var_floor_m2"] = [float(v) for v in floor_grid * lsb2]
    res.extra["grid_health"], res.extra["warnings"] = grid_health(z, k, res.dropped[-1] if res.dropped else 0)
    return res
