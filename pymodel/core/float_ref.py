"""Float64 reference of the paper's Algorithm 3 (K-means initialisation, then EM).

Vectorised in chunks of points: memory is O(chunk * K), never O(N * K).
Units are the caller's (metres for clouds); nothing here is quantised.

Far from the origin: every moment, variance and log-likelihood is computed about a centre near the
points, in float64 (a fit about the cloud's centre, :func:`centre`; each chunk's densities about the
chunk's), so a cloud at a survey offset (UTM: 5e5 m) with millimetre structure fits and scores as
it does at the origin. Expanded about the origin, (x - mu)^2 / var and tau / eta - mu^2 would
cancel 1e11 against 1e11 and keep no digit of a 1e-5 m^2 variance.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .converge import Schedule
from .update import Params, update_params

CHUNK = 8192
LOG_2PI = float(np.log(2.0 * np.pi))
REG_COVAR = 1e-6  # m^2, scikit-learn's default reg_covar


def initial_means(points: np.ndarray, k: int) -> np.ndarray:
    """Alg. 3 line 1: K means sampled at equal intervals (index floor(j*N/K)) from the cloud."""
    n = points.shape[0]
    idx = (np.arange(k, dtype=np.int64) * n) // k
    return np.asarray(points, np.float64)[idx].copy()


def kmeans_params(mu: np.ndarray) -> Params:
    """Alg. 3 line 2: equal weights, identity covariance."""
    k = mu.shape[0]
    return Params(pi=np.full(k, 1.0 / k), mu=mu.astype(np.float64), var=np.ones((k, 3)))


INITS = ("interval", "random")


def initial_params(points: np.ndarray, k: int, init: str = "interval", seed: int = 0,
                   km_iters: int = 10) -> Params:
    """Starting parameters of Algorithm 3, in the points' own unit.

    init = "interval": means at equal intervals (Alg. 3 line 1); "random": K distinct
    points drawn with ``seed`` (the paper's random initialisation, Fig. 4a). When K-means
    passes follow, weights are equal and covariances the identity (Alg. 3 line 2). When EM
    starts directly (km_iters = 0) the identity has no meaning in an arbitrary unit, so each
    component starts with the cloud's per-axis variance divided by K^(2/3) (the variance of
    one of K equal cells of the cloud).
    """
    x = np.asarray(points, np.float64)
    if init == "interval":
        mu = initial_means(x, k)
    elif init == "random":
        mu = x[np.random.default_rng(seed).choice(x.shape[0], size=k, replace=False)].copy()
    else:
        raise ValueError(f"init must be one of {INITS}, not {init!r}")
    p = kmeans_params(mu)
    if km_iters == 0:
        p.var = np.tile(np.maximum(x.var(axis=0), 1e-30) / k ** (2.0 / 3.0), (k, 1))
    return p


def _chunks(n: int, chunk: int):
    for s in range(0, n, chunk):
        yield s, min(n, s + chunk)


def centre(x: np.ndarray) -> np.ndarray:
    """A point near a cloud's points, (3,): the middle of its bounding box. Moments are taken about
    it (module docstring); any such point would do, this one makes |x - c| smallest in the worst case."""
    x = np.asarray(x, np.float64)
    return 0.5 * (x.min(axis=0) + x.max(axis=0)) if x.shape[0] else np.zeros(3)


def log_weighted_densities(x: np.ndarray, p: Params) -> np.ndarray:
    """log(pi_k N(x | mu_k, diag var_k)) for a chunk: (C, K). Empty components give -inf."""
    with np.errstate(divide="ignore"):
        logpi = np.log(p.pi)
    prec = 1.0 / p.var
    # sum_d (x_d - mu_d)^2 / var_d, expanded to keep it a matmul, about the chunk's centre so that the
    # three terms stay near the size of the cloud, not of its distance from the origin
    c = centre(x)
    x = x - c
    mu = p.mu - c
    maha = (x * x) @ prec.T - 2.0 * x @ (mu * prec).T + np.sum(mu * mu * prec, axis=1)
    lognorm = -0.5 * (3 * LOG_2PI + np.sum(np.log(p.var), axis=1))
    return logpi + lognorm - 0.5 * maha


def _logsumexp(a: np.ndarray) -> np.ndarray:
    m = np.max(a, axis=1, keepdims=True)
    m = np.where(np.isfinite(m), m, 0.0)
    return (m + np.log(np.sum(np.exp(a - m), axis=1, keepdims=True)))[:, 0]


def loglik(points: np.ndarray, p: Params, chunk: int = CHUNK) -> float:
    """Mean log-likelihood per point."""
    x = np.asarray(points, np.float64)
    tot = 0.0
    for s, e in _chunks(x.shape[0], chunk):
        tot += float(_logsumexp(log_weighted_densities(x[s:e], p)).sum())
    return tot / x.shape[0]


def em_stats(points: np.ndarray, p: Params, chunk: int = CHUNK):
    """One EM pass (Alg. 1 lines 3-14): eta (K,), rho (K,3), tau (K,3) and the mean log-likelihood."""
    x = np.asarray(points, np.float64)
    k = p.k
    eta = np.zeros(k)
    rho = np.zeros((k, 3))
    tau = np.zeros((k, 3))
    ll = 0.0
    for s, e in _chunks(x.shape[0], chunk):
        xc = x[s:e]
        lw = log_weighted_densities(xc, p)
        lse = _logsumexp(lw)
        ll += float(lse.sum())
        r = np.exp(lw - lse[:, None])
        eta += r.sum(axis=0)
        rho += r.T @ xc
        tau += r.T @ (xc * xc)
    return eta, rho, tau, ll / x.shape[0]


def km_stats(points: np.ndarray, mu: np.ndarray, chunk: int = CHUNK):
    """One K-means pass (Alg. 2 lines 3-10): nearest centre (ties to the lowest index)."""
    x = np.asarray(points, np.float64)
    k = mu.shape[0]
    eta = np.zeros(k)
    rho = np.zeros((k, 3))
    tau = np.zeros((k, 3))
    for s, e in _chunks(x.shape[0], chunk):
        xc = x[s:e]
        d2 = ((xc[:, None, :] - mu[None, :, :]) ** 2).sum(axis=2)
        lab = np.argmin(d2, axis=1)
        eta += np.bincount(lab, minlength=k)
        for d in range(3):
            rho[:, d] += np.bincount(lab, weights=xc[:, d], minlength=k)
            tau[:, d] += np.bincount(lab, weights=xc[:, d] ** 2, minlength=k)
    return eta, rho, tau


@dataclass
class FitResult:
    params: Params
    algs: list[str] = field(default_factory=list)  # "km" / "em" per pass
    loglik: list[float] = field(default_factory=list)  # mean LL of the parameters after each pass
    empty: list[int] = field(default_factory=list)  # empty components after each pass
    dropped: list[int] = field(default_factory=list)  # points that contributed nothing (fixed only)
    change: list[float] = field(default_factory=list)  # each pass's parameter change (converge.py)
    stop: dict = field(default_factory=dict)  # passes run and why they ended (converge.Schedule.summary)
    extra: dict = field(default_factory=dict)

    def record(self, alg: str, ll: float, empty: np.ndarray, dropped: int, progress=None,
               change: float = float("nan")) -> None:
        """Book-keeping after one pass."""
        self.algs.append(alg)
        self.loglik.append(ll)
        self.empty.append(int(np.sum(empty)))
        self.dropped.append(int(dropped))
        self.change.append(float(change))
        if progress:
            progress()


def fit(
    points: np.ndarray,
    k: int,
    km_iters: int = 10,
    em_iters: int = 25,
    tol: float | None = None,
    reg: float = REG_COVAR,
    chunk: int = CHUNK,
    track_ll: bool = True,
    init: str = "interval",
    seed: int = 0,
    progress=None,
    floor=0.0,
    start: Params | None = None,
) -> FitResult:
    """Algorithm 3. ``tol``: stop early (pymodel.core.converge: K-means and EM when the parameter
    change of a pass is below tol, K-means also when its means repeat); the iteration counts are
    then maxima.
    ``init``/``seed``: see :func:`initial_params`. ``floor``: a variance floor (scalar or per axis,
    m^2) above ``reg``, e.g. a fixed-point grid's resolution (pymodel.core.fixed.yardstick_floor_m).
    ``start``: begin from these parameters (a warm start, e.g. the previous frame's map) instead of
    ``init``; components with weight 0 in it stay empty.
    The passes run about the cloud's :func:`centre` (every statistic, variance and log-likelihood);
    the means are returned in the caller's coordinates."""
    c = centre(points)
    x = np.asarray(points, np.float64) - c
    if start is None:
        p = initial_params(x, k, init, seed, km_iters)
    else:
        p = start.copy()
        p.mu = p.mu - c
    res = FitResult(params=p)
    sched = Schedule(km_iters, em_iters, tol)
    for alg in sched:
        if alg == "km":
            eta, rho, tau = km_stats(x, p.mu, chunk)
        else:
            eta, rho, tau, _ = em_stats(x, p, chunk)
        prev = p
        p, empty = update_params(eta, rho, tau, p, unit=1.0, reg=reg, floor=floor)
        sched.after(alg, prev, p)
        res.record(alg, loglik(x, p, chunk) if track_ll else float("nan"), empty, 0, progress, sched.change)
        if alg == "km" and np.array_equal(p.mu, prev.mu):
            sched.repeated()
    p = p.copy()
    p.mu = p.mu + c
    res.params = p
    res.stop = sched.summary()
    return res
