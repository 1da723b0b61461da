"""DDR images of the point buffer, the parameter block and the statistics block
(docs/numerics.md section 9), for the PS and the testbenches.

Field order comes from spec.json ``layout``; element sizes from the preset.
"""

from __future__ import annotations

import numpy as np

from .ip import FixedParams, Stats
from .spec import Preset, raw

_INT = {1: "<i1", 2: "<i2"}
_UINT = {1: "<u1", 2: "<u2"}


def _fields(block: str) -> list[str]:
    return list(raw()["layout"][block]["fields"])


def pack_points(pr: Preset, z: np.ndarray) -> bytes:
    """N records x, y, z, pad (pad = 0), signed elements of point_elem_bytes."""
    z = np.asarray(z, np.int64)
    lo, hi = -(1 << (pr.bw_z - 1)), (1 << (pr.bw_z - 1)) - 1
    if z.ndim != 2 or z.shape[1] != 3 or z.min(initial=0) < lo or z.max(initial=0) > hi:
        raise ValueError(f"points must be (N, 3) codes in [{lo}, {hi}]")
    rec = np.zeros((z.shape[0], 4), np.int64)
    rec[:, :3] = z
    return rec.astype(_INT[pr.point_elem_bytes]).tobytes()


def unpack_points(pr: Preset, data: bytes) -> np.ndarray:
    rec = np.frombuffer(data, dtype=_INT[pr.point_elem_bytes]).reshape(-1, 4)
    return rec[:, :3].astype(np.int64)


def pack_params(pr: Preset, fp: FixedParams) -> bytes:
    """K records mu_x..mu_z (signed), rstd_x..rstd_z, w (unsigned), pad."""
    e = pr.param_elem_bytes
    assert _fields("params")[:7] == ["mu_x", "mu_y", "mu_z", "rstd_x", "rstd_y", "rstd_z", "w"]
    k = fp.k
    mu = np.asarray(fp.mu, np.int64).astype(_INT[e]).view(_UINT[e]).reshape(k, 3)
    rec = np.zeros((k, 8), dtype=_UINT[e])
    rec[:, 0:3] = mu
    rec[:, 3:6] = np.asarray(fp.rstd, np.int64)
    rec[:, 6] = np.asarray(fp.w, np.int64)
    return rec.tobytes()


def unpack_params(pr: Preset, data: bytes) -> FixedParams:
    e = pr.param_elem_bytes
    rec = np.frombuffer(data, dtype=_UINT[e]).reshape(-1, 8)
    mu = rec[:, 0:3].copy().view(_INT[e]).astype(np.int64)
    return FixedParams(mu=mu, rstd=rec[:, 3:6].astype(np.int64), w=rec[:, 6].astype(np.int64))


def pack_stats(st: Stats) -> bytes:
    """K records eta, rho(3), tau(3), pad as int64, then the trailer dropped, points, 0 x 6."""
    k = st.eta.shape[0]
    rec = np.zeros((k + 1, 8), np.int64)
    rec[:k, 0] = st.eta
    rec[:k, 1:4] = st.rho
    rec[:k, 4:7] = st.tau
    rec[k, 0] = st.dropped
    rec[k, 1] = st.points
    return rec.astype("<i8").tobytes()


def unpack_stats(data: bytes, k: int) -> Stats:
    rec = np.frombuffer(data, dtype="<i8")
    if rec.size != (k + 1) * 8:
        raise ValueError(f"statistics block for K={k} is {(k + 1) * 64} bytes, got {len(data)}")
    rec = rec.reshape(k + 1, 8).astype(np.int64)
    return Stats(eta=rec[:k, 0].copy(), rho=rec[:k, 1:4].copy(), tau=rec[:k, 4:7].copy(),
                 dropped=int(rec[k, 0]), points=int(rec[k, 1]))
