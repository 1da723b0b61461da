"""Distribution-to-distribution (D2D) GMM registration, after Tabib et al.,
"On-manifold GMM registration" (RA-L 2018; the GAME paper's [5]).

Find the rigid transform T = (R, t) that carries the *source* GMM into the frame of the
*target* GMM by maximising the L2 cross term of the two mixtures

    f(R, t) = sum_m sum_k  w_m v_k  N(mu_m - R nu_k - t ; 0, L_m + R O_k R^T)

(target m: weight w, mean mu, covariance L; source k: weight v, mean nu, covariance O).
The reported *score* is f normalised by the (transform-invariant) self terms,
f / sqrt(f_tt f_ss), which is 1 for identical mixtures. The rotation is an axis-angle
vector; the gradient is analytic (left perturbation, then the left Jacobian of SO(3))
and checked against finite differences in the tests. An optional first stage uses
*isoplanar* covariances (each flattened to a disc: its two largest variances averaged,
the smallest set to EPS_ISO times that), which widens the basin of convergence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from ..core.update import Params

LOG_2PI = float(np.log(2.0 * np.pi))
EPS_ISO = 1e-3


def _hat(v: np.ndarray) -> np.ndarray:
    """Skew matrices [v]x for v (..., 3)."""
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


_E_HAT = _hat(np.eye(3))  # [e_i]x, (3, 3, 3)


def left_jacobian(w: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(w))
    K = _hat(w)
    if th < 1e-8:
        return np.eye(3) + 0.5 * K
    return np.eye(3) + (1 - np.cos(th)) / th**2 * K + (th - np.sin(th)) / th**3 * (K @ K)


@dataclass
class Mixture:
    """Weights (K,), means (K,3), full covariances (K,3,3). Only components with w > 0 are kept."""

    w: np.ndarray
    mu: np.ndarray
    cov: np.ndarray

    @staticmethod
    def from_params(p: Params) -> "Mixture":
        live = p.pi > 0
        w = p.pi[live] / p.pi[live].sum()
        cov = np.zeros((int(live.sum()), 3, 3))
        idx = np.arange(3)
        cov[:, idx, idx] = p.var[live]
        return Mixture(w=w, mu=p.mu[live].astype(np.float64), cov=cov)

    @staticmethod
    def of(m: "Params | Mixture") -> "Mixture":
        return m if isinstance(m, Mixture) else Mixture.from_params(m)

    @staticmethod
    def from_file(path) -> "Mixture":
        from .io import read_gmm_full

        w, mu, cov = read_gmm_full(path)
        live = w > 0
        return Mixture(w=w[live] / w[live].sum(), mu=mu[live], cov=cov[live])

    def transformed(self, T: np.ndarray) -> "Mixture":
        R, t = T[:3, :3], T[:3, 3]
        return Mixture(w=self.w, mu=self.mu @ R.T + t, cov=np.einsum("ij,kjl,ml->kim", R, self.cov, R))

    def isoplanar(self) -> "Mixture":
        ev, U = np.linalg.eigh(self.cov)  # ascending
        s = 0.5 * (ev[:, 1] + ev[:, 2])
        lam = np.stack([EPS_ISO * s, s, s], axis=1)
        cov = np.einsum("kij,kj,klj->kil", U, lam, U)
        return Mixture(w=self.w, mu=self.mu, cov=cov)


def _cross(tgt: Mixture, src: Mixture, R: np.ndarray, t: np.ndarray, grad: bool):
    """f and (optionally) df/d(delta) (left rotation perturbation) and df/dt."""
    a = src.mu @ R.T  # R nu_k, (K,3)
    M = np.einsum("ij,kjl,ml->kim", R, src.cov, R)  # R O_k R^T, (K,3,3)
    d = tgt.mu[:, None, :] - a[None, :, :] - t  # (M,K,3)
    S = tgt.cov[:, None] + M[None]  # (M,K,3,3)
    Si = np.linalg.inv(S)
    _, logdet = np.linalg.slogdet(S)
    Sid = np.einsum("mkij,mkj->mki", Si, d)
    maha = np.einsum("mki,mki->mk", d, Sid)
    g = np.exp(-0.5 * (3 * LOG_2PI + logdet + maha)) * (tgt.w[:, None] * src.w[None, :])
    f = float(g.sum())
    if not grad:
        return f, None, None
    gt = np.einsum("mk,mki->i", g, Sid)  # df/dt
    # rotation: from d (d -> d + [a]x delta) and from S (S -> S + [delta]x M - M [delta]x)
    g_d = np.einsum("mk,mki->i", g, np.cross(np.broadcast_to(a[None], d.shape), Sid))
    B = 0.5 * (np.einsum("mki,mkj->mkij", Sid, Sid) - Si)
    Mb = np.broadcast_to(M[None], S.shape)
    C = Mb @ B - B @ Mb  # (M,K,3,3)
    g_s = np.einsum("mk,mkij,nji->n", g, C, _E_HAT)
    return f, g_d + g_s, gt


def _self_term(m: Mixture) -> float:
    d = m.mu[:, None, :] - m.mu[None, :, :]
    S = m.cov[:, None] + m.cov[None]
    _, logdet = np.linalg.slogdet(S)
    maha = np.einsum("abi,abi->ab", d, np.linalg.solve(S, d[..., None])[..., 0])
    return float((np.exp(-0.5 * (3 * LOG_2PI + logdet + maha)) * np.outer(m.w, m.w)).sum())


def objective(x: np.ndarray, tgt: Mixture, src: Mixture) -> tuple[float, np.ndarray]:
    """-log f and its gradient with respect to x = (axis-angle (3), t (3))."""
    R = Rotation.from_rotvec(x[:3]).as_matrix()
    f, gdelta, gt = _cross(tgt, src, R, x[3:], grad=True)
    if f <= 0:
        return 1e300, np.zeros(6)
    gw = left_jacobian(x[:3]).T @ gdelta
    return -np.log(f), -np.concatenate([gw, gt]) / f


@dataclass
class Result:
    T: np.ndarray  # 4x4, source -> target
    score: float  # normalised cross term, 1 = identical mixtures
    iterations: int
    success: bool


def to_matrix(x: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(x[:3]).as_matrix()
    T[:3, 3] = x[3:]
    return T


def from_matrix(T: np.ndarray) -> np.ndarray:
    T = np.asarray(T, np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"a transform is 4x4, got {T.shape}")
    return np.concatenate([Rotation.from_matrix(T[:3, :3]).as_rotvec(), T[:3, 3]])


def register(source: Params | Mixture, target: Params | Mixture, init: np.ndarray | None = None,
             isoplanar: bool = True,
             max_iter: int = 200) -> Result:
    """Transform carrying ``source`` onto ``target`` (4x4).

    Starts from ``init``; without one, from the identity rotation and the translation that
    aligns the weighted mean positions of the two maps (right for two views of the same
    object, wrong for partial overlaps: pass an init there). The optimisation runs about the
    target's weighted mean (so maps at survey offsets register as at the origin); the transform
    returned is in the maps' own coordinates.
    """
    src, tgt = Mixture.of(source), Mixture.of(target)
    # about the target's centre c (rotations about a point near the maps, not the origin, which may lie
    # kilometres away in survey coordinates): x' = x - c, and T's translation t <-> t' = R c + t - c
    c = tgt.w @ tgt.mu
    src = Mixture(w=src.w, mu=src.mu - c, cov=src.cov)
    tgt = Mixture(w=tgt.w, mu=tgt.mu - c, cov=tgt.cov)
    if init is None:
        x = np.zeros(6)
        x[3:] = tgt.w @ tgt.mu - src.w @ src.mu
    else:
        x = from_matrix(init)
        x[3:] = x[3:] + np.asarray(init, np.float64)[:3, :3] @ c - c
    iters = 0
    ok = True
    stages = [(tgt.isoplanar(), src.isoplanar())] if isoplanar else []
    stages.append((tgt, src))
    for tg, sr in stages:
        with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
            r = minimize(objective, x, args=(tg, sr), jac=True, method="BFGS",
                         options={"maxiter": max_iter, "gtol": 1e-9})
        x, iters, ok = r.x, iters + int(r.nit), bool(r.success) or r.status == 2
    R = Rotation.from_rotvec(x[:3]).as_matrix()
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        f, _, _ = _cross(tgt, src, R, x[3:], grad=False)
        score = f / np.sqrt(_self_term(tgt) * _self_term(src))
    T = to_matrix(x)
    T[:3, 3] = T[:3, 3] - R @ c + c
    # no overlap to speak of (a score of 0, or one that over- or underflowed) is no success
    ok = ok and bool(np.isfinite(score) and score > 0 and np.all(np.isfinite(T)))
    return Result(T=T, score=float(score), iterations=iters, success=ok)


def rotation_error_deg(Ta: np.ndarray, Tb: np.ndarray) -> float:
    """Geodesic angle between the rotations of two transforms, degrees."""
    Rd = Ta[:3, :3].T @ Tb[:3, :3]
    c = np.clip((np.trace(Rd) - 1) / 2, -1.0, 1.0)
    return float(np.degrees(np.arccos(c)))


def translation_error(Ta: np.ndarray, Tb: np.ndarray) -> float:
    return float(np.linalg.norm(Ta[:3, 3] - Tb[:3, 3]))


def read_transform(path) -> np.ndarray:
    from .io import InputError

    try:
        T = np.loadtxt(path, ndmin=2)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read a 4x4 transform ({exc})") from None
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InputError(f"{path}: expected 4 rows of 4 numbers, got shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise InputError(f"{path}: the 3x3 block is not a rotation")
    return T
