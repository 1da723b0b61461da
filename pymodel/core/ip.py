"""Bit-exact integer model of the KmEM IP (docs/numerics.md sections 3 to 7): for every pass, exactly
the integers the RTL computes and writes to DDR.

Every function takes and returns int64 numpy arrays of the codes the RTL holds. The stage functions
(calprob_*, allocate_*, collect) are public so module testbenches can use them as scoreboards;
run_pass is a whole pass. The PS side (UpdateParam glue, quantisation, the per-pass settings,
Algorithm 3's schedule) is pymodel.core.fixed.

Shapes: z (N,3); mu, rstd (K,3); w (K,); g, r, L (N,K).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spec import Preset, phi_lut, preset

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

    def same_as(self, other: "FixedParams") -> bool:
        """The same block and settings: a pass on either gives the same statistics."""
        return (np.array_equal(self.mu, other.mu) and np.array_equal(self.rstd, other.rstd)
                and np.array_equal(self.w, other.w) and self.g_frac == other.g_frac
                and self.a_shift == other.a_shift and tuple(self.km_shift) == tuple(other.km_shift))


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
    s_t = s normalised to [2^15, 2^16); and the s = 0 mask (e = 0 and q = 2^16 - 1 there, the
    divider's result for s_t = 0: it means nothing and no consumer reads it, rtl/recip_unit.v)."""
    s = np.asarray(s, np.int64)
    zero = s == 0
    ss = np.where(zero, 1, s)
    e = np.frexp(ss.astype(np.float64))[1].astype(np.int64) - 1  # exact: s < 2^53
    st = np.where(e >= 15, ss >> np.maximum(e - 15, 0), ss << np.maximum(15 - e, 0))
    q = np.where(zero, (1 << 16) - 1, RECIP_NUM // st)  # [2^15, 2^16 - 1]
    return np.where(zero, 0, e), q, zero


def calprob_far(pr: Preset, z: np.ndarray, params: FixedParams) -> np.ndarray:
    """The far word L (C,K), EM mode: L_k = sum_j min(|u_j| >> sh_lut, size - 1), the three phi-table
    indices as the RTL clamps them: the L1 distance in units of sigma / 64 (|u| >= 8 counts as 8);
    2^bw_l - 1 where w_k = 0."""
    d = z[:, None, :] - (params.mu[None, :, :] << pr.sh_mu)
    a = np.minimum(rshift_round(np.abs(d) * params.rstd[None, :, :], pr.sh_u), pr.u_max)
    far = np.minimum(a >> pr.sh_lut, pr.lut_size - 1).sum(axis=2)
    return np.where(params.w[None, :] > 0, far, pr.l_dead)


def allocate_em(pr: Preset, g: np.ndarray, far: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """r (C,K) and the far mask (C,) of s = 0. One reciprocal per point.

    A far point (every g rounded to 0) goes wholly to the component nearest in units of sigma:
    r_one at argmin_k L_k (``far``, ties to the lowest index), unless no component is live (every L
    is 2^bw_l - 1), when r = 0. ``far`` may hold only the far points' rows, in order; without it
    the far points keep r = 0 (AllocateResp's testbench drives both)."""
    s = g.sum(axis=1)  # exact, < 2^bw_s
    e, q, dropped = reciprocal(s)
    sh = (16 + e - pr.bw_r)[:, None]
    r = np.minimum(rshift_round(g * q[:, None], sh), pr.r_one)
    if far is not None and dropped.any():
        far = far if far.shape[0] == int(dropped.sum()) else far[dropped]
        lab = np.argmin(far, axis=1)
        live = far[np.arange(far.shape[0]), lab] < pr.l_dead
        rows = np.nonzero(dropped)[0]
        r[rows[live], lab[live]] = pr.r_one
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
            g = calprob_em(pr, zc, params, amp)
            r, dm = allocate_em(pr, g)
            if dm.any():  # far points: to the nearest component in sigma (L only where it is needed)
                r, _ = allocate_em(pr, g, calprob_far(pr, zc[dm], params))
            dropped += int(dm.sum())
        else:
            r = allocate_km(pr, calprob_km(pr, zc, params.mu, params.km_shift))
        e, rh, t = collect(pr, zc, r)
        eta += e
        rho += rh
        tau += t
    return Stats(eta=eta, rho=rho, tau=tau, dropped=dropped, points=int(z.shape[0]))
