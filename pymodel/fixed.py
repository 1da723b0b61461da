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
from .quant import Grid, choose_fl, code_range, round_half_up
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
    """Parameter block codes for K components: mu (K,3) signed, rstd (K,3) and w (K,) unsigned."""

    mu: np.ndarray
    rstd: np.ndarray
    w: np.ndarray
    g_frac: int | None = None  # fractional length of g for this pass (None: the preset's)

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
def amplitude(pr: Preset, params: FixedParams) -> np.ndarray:
    """A_k = round(W_k * R_k0 * R_k1 * R_k2 >> sh_A), saturated to bw_A bits. Constant over a pass."""
    w = params.w.astype(object)
    r = params.rstd.astype(object)
    a = w * r[:, 0] * r[:, 1] * r[:, 2]  # exact (up to 64 bits for exp2)
    if pr.sh_A > 0:
        a = (a + (1 << (pr.sh_A - 1))) >> pr.sh_A
    amax = (1 << pr.bw_A) - 1
    return np.array([min(int(v), amax) for v in a], dtype=np.int64)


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
    """The G_SHIFT register value for a pass: sh_g = f_A + f_Phi - g_frac, in [0, sh_g_max]."""
    f_g = pr.f_g if params.g_frac is None else params.g_frac
    sh = pr.f_A + pr.f_Phi - f_g
    if not 0 <= sh <= pr.sh_g_max:
        raise ValueError(f"g_frac {f_g} gives G_SHIFT {sh}, outside 0..{pr.sh_g_max}")
    return sh


def calprob_km(pr: Preset, z: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Squared distance D (C,K) = sum_d (z_d - mu_d << sh_mu)^2, K-means mode (exact)."""
    d = z[:, None, :] - (mu[None, :, :] << pr.sh_mu)
    return np.sum(d * d, axis=2)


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
            r = allocate_km(pr, calprob_km(pr, zc, params.mu))
        e, rh, t = collect(pr, zc, r)
        eta += e
        rho += rh
        tau += t
    return Stats(eta=eta, rho=rho, tau=tau, dropped=dropped, points=int(z.shape[0]))


# ------------------------------------------------------------------ PS side
def stats_to_params(pr: Preset, st: Stats, prev: Params, reg_grid: float) -> tuple[Params, np.ndarray]:
    """UpdateParam on integer statistics; result in grid units (float64)."""
    return update_params(
        st.eta, st.rho, st.tau * float(1 << pr.sh_tau), prev, unit=float(pr.r_one), reg=reg_grid
    )


def quantize_params(pr: Preset, p: Params, empty: np.ndarray | None = None,
                    g_rule: str = "sigma1") -> FixedParams:
    """Float parameters (grid units) -> parameter block codes.

    mu: round(mu / 2^sh_mu), saturated; RStd: round(2^f_rstd / sigma) in [1, rstd_max];
    W: round(pi / max(pi) * w_max) in [1, w_max] for live components, 0 for empty ones;
    g_frac: :func:`choose_g_frac`.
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
    fp = FixedParams(mu=mu, rstd=rstd, w=w)
    fp.g_frac = choose_g_frac(pr, fp, g_rule)
    return fp


def g_frac_range(pr: Preset) -> tuple[int, int]:
    """Legal g fractional lengths: the shift sh_g = f_A + f_Phi - g_frac stays in [0, bw_A + bw_Phi - 1]."""
    top = pr.f_A + pr.f_Phi
    return top - (pr.bw_A + pr.bw_Phi - 1), top


def g_probe_values(pr: Preset, fp: FixedParams, u_probe: int) -> np.ndarray:
    """Real value of g that each live component gives a point at |u| = u_probe on every axis."""
    lut = phi_lut(pr.name)
    ph = int(lut[u_probe << pr.lut_index_frac]) if u_probe < pr.lut_size >> pr.lut_index_frac else 0
    big = int(rshift_round(rshift_round(ph * ph, pr.bw_phi) * ph, pr.bw_phi))
    amp = amplitude(pr, fp).astype(np.float64)
    vals = amp * big * 2.0 ** (-(pr.f_A + pr.f_Phi))
    return vals[(fp.w > 0) & (vals > 0)]


def choose_g_frac(pr: Preset, fp: FixedParams, rule: str = "sigma1") -> int:
    """The PS's per-pass choice of g's fractional length (register G_SHIFT = f_A + f_Phi - g_frac).

    sigma1 (the spec's rule): Eq. 10 over the g each live component gives a point one
    standard deviation away on every axis. peak: the same at the centre. preset: the
    fixed value in spec.json (what a design without the register would use).
    """
    if rule == "preset":
        return pr.f_g
    u = {"sigma1": 1, "peak": 0}[rule]
    vals = g_probe_values(pr, fp, u)
    if vals.size == 0:
        return pr.f_g
    lo, hi = g_frac_range(pr)
    return choose_fl(vals, pr.bw_g, signed=False, candidates=range(lo, hi + 1))


def km_fixed_params(pr: Preset, mu_grid: np.ndarray) -> FixedParams:
    """K-means pass parameters: the means; equal weights and unit RStd (unused by the K-means path)."""
    k = mu_grid.shape[0]
    p = Params(pi=np.full(k, 1.0 / k), mu=mu_grid, var=np.ones((k, 3)))
    return quantize_params(pr, p)


@dataclass
class FixedFit(float_ref.FitResult):
    grid: Grid | None = None
    stats: list[Stats] = field(default_factory=list)
    params_hw: list[FixedParams] = field(default_factory=list)


def to_metres(grid: Grid, p: Params) -> Params:
    return Params(pi=p.pi.copy(), mu=grid.from_grid(p.mu), var=p.var * grid.lsb_m**2)


def fit(
    points_m: np.ndarray,
    k: int,
    preset_name: str | None = None,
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
) -> FixedFit:
    """Algorithm 3 on the integer model, with the PS steps in float64.

    Returns the map in metres (``params``), the grid, and per pass: log-likelihood of the
    float map on the original points, empty components, dropped points (and, with
    ``keep_stats``, the Stats and the parameter codes the IP was given).
    ``pass_fn(z, hw, alg) -> Stats`` runs one pass instead of :func:`run_pass` (the co-simulation
    passes the RTL here; the schedule and every PS step stay this function's).
    """
    pr = preset(preset_name)
    if pr.is_float:
        raise ValueError("the float preset has no fixed-point model; use float_ref")
    x = np.asarray(points_m, np.float64)
    grid = Grid.fit(x, pr.bw_z)
    z = grid.quantize_points(x)
    reg_grid = reg * 2.0 ** (2 * grid.fl)
    p = float_ref.initial_params(z.astype(np.float64), k, init, seed, km_iters)
    hw = km_fixed_params(pr, p.mu) if km_iters else quantize_params(pr, p, g_rule=g_rule)
    res = FixedFit(params=p, grid=grid)
    res.extra["z_saturated"] = grid.saturated(x)

    for i, alg in enumerate(["km"] * km_iters + ["em"] * em_iters):
        st = pass_fn(z, hw, alg) if pass_fn else run_pass(pr, z, hw, alg, chunk)
        p, empty = stats_to_params(pr, st, p, reg_grid)
        if keep_stats:
            res.stats.append(st)
            res.params_hw.append(hw)
        ll = float_ref.loglik(x, to_metres(grid, p)) if track_ll else float("nan")
        res.record(alg, ll, empty, st.dropped, progress)
        if res.converged(tol):
            break
        # the next pass: means only while K-means goes on, the full parameters for EM (Alg. 3)
        hw = km_fixed_params(pr, p.mu) if i + 1 < km_iters else quantize_params(pr, p, empty, g_rule)
    res.params = to_metres(grid, p)
    return res
