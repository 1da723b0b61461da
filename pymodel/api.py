"""The Python API: ``fit(points, k, ...)`` returns a :class:`GaussianMap`. `game fit` is this function
plus files; every option of the CLI is a keyword argument here.

>>> import numpy as np
>>> from pymodel import fit, GaussianMap
>>> rng = np.random.default_rng(0)
>>> pts = np.concatenate([rng.normal(c, 0.05, (500, 3)) for c in ([0, 0, 0], [1, 0, 0], [0, 1, 0])])
>>> m = fit(pts, 3, backend="fixed", preset="exp5")     # the bit-exact model of the IP
>>> m.k, m.means.shape, m.covariances.shape             # diagonal covariances, one row per component
(3, (3, 3), (3, 3))
>>> sorted(np.round(m.means[:, :2]).astype(int).tolist())   # one component on each blob
[[0, 0], [0, 1], [1, 0]]
>>> bool(m.log_likelihood(pts) > 1.0)                   # mean log-likelihood per point, nats
True
>>> gm = m.to_sklearn()                                 # a fitted sklearn GaussianMixture
>>> bool(np.allclose(gm.score_samples(pts), m.score_samples(pts)))
True
>>> x, labels = m.sample(10, seed=1)
>>> x.shape, labels.shape
((10, 3), (10,))

Backends: ``"float"`` (the float64 reference), ``"fixed"`` (the integer model, bit-exact to the RTL),
``"rtl"`` (every pass co-simulated on the RTL; needs the simulators of `make setup`). Bad input
raises :class:`pymodel.core.errors.InputError` with a one-line message (the CLI's).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .core import float_ref
from .core.update import Params


@dataclass
class GaussianMap:
    """A diagonal-covariance Gaussian mixture in metres: ``weights`` (K,), ``means`` (K, 3) and
    ``covariances`` (K, 3), the per-axis variances (scikit-learn's "diag" layout). Components of
    weight 0 are empty (no points went to them); they stay in the arrays so that indices are the IP's.
    ``report`` is what `game fit --report` writes (None for a loaded map); ``result`` the backend's
    fit result (per-pass log-likelihoods, the grid, for the RTL the cycle counts)."""

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    report: dict | None = field(default=None, repr=False)
    result: object | None = field(default=None, repr=False)

    def __post_init__(self):
        self.weights = np.asarray(self.weights, np.float64)
        self.means = np.asarray(self.means, np.float64)
        self.covariances = np.asarray(self.covariances, np.float64)
        k = self.weights.shape[0]
        if self.weights.ndim != 1 or self.means.shape != (k, 3) or self.covariances.shape != (k, 3):
            raise ValueError(f"weights (K,), means (K, 3), covariances (K, 3) expected; got {self.weights.shape}, "
                             f"{self.means.shape}, {self.covariances.shape}")
        if not (np.all(np.isfinite(self.covariances)) and np.all(self.covariances > 0)):
            raise ValueError("every variance must be positive and finite")

    @property
    def k(self) -> int:
        return int(self.weights.shape[0])

    @property
    def params(self) -> Params:
        return Params(pi=self.weights, mu=self.means, var=self.covariances)

    @classmethod
    def from_params(cls, p: Params, **kw) -> "GaussianMap":
        return cls(p.pi.copy(), p.mu.copy(), p.var.copy(), **kw)

    # -------------------------------------------------------------- evaluation
    def score_samples(self, points) -> np.ndarray:
        """log p(x) of every point (N,), nats (scikit-learn's score_samples)."""
        x = _points(points)
        out = np.empty(x.shape[0])
        for s in range(0, x.shape[0], float_ref.CHUNK):
            out[s:s + float_ref.CHUNK] = float_ref._logsumexp(
                float_ref.log_weighted_densities(x[s:s + float_ref.CHUNK], self.params))
        return out

    def log_likelihood(self, points) -> float:
        """Mean log-likelihood per point, nats (the figure every report of this project quotes)."""
        return float_ref.loglik(_points(points), self.params)

    def predict(self, points) -> np.ndarray:
        """The most responsible component of every point (N,)."""
        x = _points(points)
        return np.concatenate([np.argmax(float_ref.log_weighted_densities(x[s:s + float_ref.CHUNK], self.params),
                                         axis=1) for s in range(0, x.shape[0], float_ref.CHUNK)])

    def sample(self, n: int = 1, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``n`` points drawn from the map and the component of each: (n, 3), (n,)."""
        if n < 1:
            raise ValueError(f"n must be at least 1, got {n}")
        rng = np.random.default_rng(seed)
        w = self.weights / self.weights.sum()
        labels = rng.choice(self.k, size=n, p=w)
        x = self.means[labels] + rng.standard_normal((n, 3)) * np.sqrt(self.covariances[labels])
        return x, labels

    def to_sklearn(self):
        """A fitted ``sklearn.mixture.GaussianMixture`` (covariance_type "diag") with these parameters."""
        from sklearn.mixture import GaussianMixture

        gm = GaussianMixture(n_components=self.k, covariance_type="diag")
        gm.weights_ = self.weights.copy()
        gm.means_ = self.means.copy()
        gm.covariances_ = self.covariances.copy()
        gm.precisions_cholesky_ = 1.0 / np.sqrt(self.covariances)
        gm.precisions_ = 1.0 / self.covariances
        gm.converged_ = True
        gm.n_iter_ = len(self.report["algs"]) if self.report else 0
        gm.lower_bound_ = self.report["final_loglik"] if self.report else -np.inf
        gm.n_features_in_ = 3
        return gm

    # -------------------------------------------------------------- files
    def save(self, path: str | os.PathLike) -> Path:
        """gira3d's .gmm text format (what `game fit --out map.gmm` writes); all-or-nothing."""
        from .apps import io

        io.write_gmm(path, self.params)
        return Path(path)

    @classmethod
    def load(cls, path: str | os.PathLike) -> "GaussianMap":
        """A diagonal .gmm map (full covariances are an error: GAME's maps are diagonal)."""
        from .apps import io

        return cls.from_params(io.read_gmm(path))

    def save_mesh(self, path: str | os.PathLike, sigma: float = 2.0) -> Path:
        """The components as ellipsoid meshes in one PLY (pymodel.apps.mesh: `game fit --mesh`)."""
        from .apps import mesh

        return mesh.write_mesh(path, self.params, sigma=sigma)


def _points(points) -> np.ndarray:
    from .apps import io

    return io.check_points(np.asarray(points, np.float64))


def fit(points, k: int = 128, *, backend: str = "fixed", preset: str | None = None, km_iters: int = 10,
        em_iters: int = 25, tol: float | None = None, init: str = "interval", seed: int = 0,
        var_floor: float | None = None, sim: str = "verilator", k_max: int | None = None, clock_mhz: float = 250.0,
        n: int | None = None, camera: str | None = None, max_depth: float | None = None, drop_invalid: bool = False,
        skip_bad_rows: bool = False, progress=None, source: str | None = None) -> GaussianMap:
    """Map a point cloud with K Gaussians: 10 K-means + 25 EM passes of the paper's Algorithm 3.

    ``points``: an (N, 3) array in metres, or the path of a cloud file (PLY, PCD, XYZ/PTS, CSV) or of
    a depth PNG (with ``camera``), read as `game fit INPUT` reads it (``n``: voxel-filter to about
    n points; ``drop_invalid``, ``skip_bad_rows``, ``max_depth`` as the CLI's options). ``backend``
    "float", "fixed" or "rtl"; ``preset`` a fixed-point preset (docs/numerics.md section 11; default
    the spec's, Exp5); ``tol`` stops early on the parameter change (docs/numerics.md section 13);
    ``init``/``seed`` the initial means; ``var_floor`` a variance floor in m^2 (float and fixed);
    ``sim``/``k_max``/``clock_mhz`` the RTL backend's simulator, build and clock (for the fps in the
    report). ``progress``: called once per pass; ``source``: the input's name in the report. Raises
    InputError on bad input and RuntimeError when the co-simulation fails or a pass differs from the
    model.
    """
    from . import mapping
    from .apps import io
    from .core.errors import InputError

    # the arguments load_points and filter_to would otherwise name by their CLI flags
    if n is not None:
        mapping.check_int(n, "n", 1)
    if max_depth is not None and (isinstance(max_depth, bool) or not isinstance(max_depth, (int, float))
                                  or not (max_depth > 0 and np.isfinite(max_depth))):
        raise InputError(f"max_depth must be a positive depth in metres, got {max_depth!r}")
    for name, flag in (("drop_invalid", drop_invalid), ("skip_bad_rows", skip_bad_rows)):
        if not isinstance(flag, (bool, np.bool_)):
            raise InputError(f"{name} must be True or False, got {flag!r}")
    if isinstance(points, (str, os.PathLike)):
        source = source or str(points)
        pts = mapping.load_points(str(points), None, n, seed, camera, drop_invalid, max_depth, skip_bad_rows)
    else:
        source = source or "array"
        pts = io.check_points(np.asarray(points, np.float64))
        if n is not None:
            pts = mapping.filter_to(pts, n)
    s = mapping.FitSettings(k=k, backend=backend, preset=preset, km_iters=km_iters, em_iters=em_iters, tol=tol,
                            init=init, seed=seed, var_floor=var_floor, sim=sim, k_max=k_max, clock_mhz=clock_mhz)
    res, report = mapping.fit_with_report(pts, s, source, progress=progress)
    return GaussianMap.from_params(res.params, report=report, result=res)
