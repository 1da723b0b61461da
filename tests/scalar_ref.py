"""A second, deliberately naive implementation of docs/numerics.md: one point at a
time, one component at a time, Python integers only (no numpy, no vectorisation).

It exists to check pymodel.core.fixed, which is vectorised and therefore easy to get
subtly wrong (broadcasting, shifts on arrays, int64 overflow). Written from the
document, not from pymodel.core.fixed.
"""

from __future__ import annotations

import math


def rnd(x: int, sh: int) -> int:
    """Round half up, then shift right by sh (sh may be 0; negative means shift left)."""
    if sh > 0:
        return (x + (1 << (sh - 1))) >> sh
    return x << (-sh)


def phi_entry(p, i: int) -> int:
    if i >= p.lut_size:
        return 0
    u = (i + 0.5) / (1 << p.lut_index_frac)
    v = math.floor(math.exp(-0.5 * u * u) / math.sqrt(2 * math.pi) * (1 << p.f_phi) + 0.5)
    return min(v, (1 << p.bw_phi) - 1)


def far_one(p, z, mu, rstd, w) -> int:
    """The far word of one component: the sum over axes of the (clamped) table index; w = 0: all ones."""
    if w == 0:
        return (1 << p.bw_l) - 1
    total = 0
    for d in range(3):
        diff = z[d] - (mu[d] << p.sh_mu)
        u = min(rnd(abs(diff) * rstd[d], p.sh_u), (1 << (p.bw_u - 1)) - 1)
        total += min(u >> (p.f_u - p.lut_index_frac), p.lut_size - 1)
    return total


def g_one(p, z, mu, rstd, w, g_frac, a_shift) -> int:
    a_sh = min(a_shift, p.sh_A_max)  # the IP clamps A_SHIFT
    a_full = w * rstd[0] * rstd[1] * rstd[2]
    A = min(rnd(a_full, a_sh), (1 << p.bw_A) - 1)
    phis = []
    for d in range(3):
        diff = z[d] - (mu[d] << p.sh_mu)
        prod = abs(diff) * rstd[d]
        u = min(rnd(prod, p.sh_u), (1 << (p.bw_u - 1)) - 1)
        phis.append(phi_entry(p, u >> (p.f_u - p.lut_index_frac)))
    t = rnd(phis[0] * phis[1], p.bw_phi)
    Phi = rnd(t * phis[2], p.bw_phi)
    return min(rnd(A * Phi, p.f_A - a_sh + p.f_Phi - g_frac), (1 << p.bw_g) - 1)


def resp_em(p, gs, fars):
    s = sum(gs)
    if s == 0:  # a far point: wholly to the nearest live component in units of sigma, if there is one
        best = min(range(len(fars)), key=lambda j: (fars[j], j))
        r = [0] * len(gs)
        if fars[best] < (1 << p.bw_l) - 1:
            r[best] = (1 << p.bw_r) - 1
        return r, True
    e = s.bit_length() - 1
    st = s >> (e - 15) if e >= 15 else s << (15 - e)
    q = ((1 << 31) - 1) // st
    out = []
    for g in gs:
        out.append(min(rnd(g * q, 16 + e - p.bw_r), (1 << p.bw_r) - 1))
    return out, False


def resp_km(p, z, mus, km_shift):
    best, best_d = None, None
    for k, mu in enumerate(mus):
        # each axis' squared difference in the finest axis' unit: times 4^KM_SHIFT
        dist = sum((z[d] - (mu[d] << p.sh_mu)) ** 2 * 4 ** km_shift[d] for d in range(3))
        if best_d is None or dist < best_d:
            best, best_d = k, dist
    r = [0] * len(mus)
    r[best] = (1 << p.bw_r) - 1
    return r


def run_pass(p, zs, mus, rstds, ws, alg, g_frac=None, a_shift=None, km_shift=(0, 0, 0)):
    g_frac = p.f_g if g_frac is None else g_frac
    a_shift = p.sh_A_max if a_shift is None else a_shift
    k = len(mus)
    eta = [0] * k
    rho = [[0, 0, 0] for _ in range(k)]
    tau = [[0, 0, 0] for _ in range(k)]
    dropped = 0
    for z in zs:
        if alg == "em":
            gs = [g_one(p, z, mus[j], rstds[j], ws[j], g_frac, a_shift) for j in range(k)]
            fars = [far_one(p, z, mus[j], rstds[j], ws[j]) for j in range(k)]
            r, drop = resp_em(p, gs, fars)
            dropped += drop
        else:
            r = resp_km(p, z, mus, km_shift)
        for j in range(k):
            eta[j] += r[j]
            for d in range(3):
                rho[j][d] += r[j] * z[d]
                tau[j][d] += (r[j] * z[d] * z[d]) >> p.sh_tau
    return eta, rho, tau, dropped
