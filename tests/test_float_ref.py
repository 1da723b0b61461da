"""Float64 reference: Algorithm 3, cross-checked against scikit-learn and brute force."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.distance import cdist
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import GaussianMixture

from pymodel.apps import scenes
from pymodel.core import float_ref
from pymodel.core.update import Params, update_params


def _one_em_pass(x, p, reg):
    eta, rho, tau, _ = float_ref.em_stats(x, p, chunk=1000)
    return update_params(eta, rho, tau, p, reg=reg)[0]


@pytest.mark.parametrize("k", [3, 16])
def test_one_em_pass_matches_sklearn(rng, k):
    x = scenes.blobs(k=max(k // 2, 2), n=3000, seed=1).points
    idx = rng.choice(x.shape[0], k, replace=False)
    p0 = Params(pi=np.full(k, 1.0 / k), mu=x[idx], var=np.full((k, 3), 0.05))
    reg = 1e-6
    ours = _one_em_pass(x, p0, reg)
    gm = GaussianMixture(k, covariance_type="diag", max_iter=1, tol=0.0, reg_covar=reg,
                         weights_init=p0.pi, means_init=p0.mu, precisions_init=1.0 / p0.var)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gm.fit(x)
    assert np.allclose(ours.mu, gm.means_, rtol=1e-9, atol=0)
    assert np.allclose(ours.var, gm.covariances_, rtol=1e-9, atol=0)
    assert np.allclose(ours.pi, gm.weights_, rtol=1e-9, atol=0)


def test_kmeans_pass_is_nearest_centre_with_ties_to_lowest(rng):
    x = rng.normal(size=(2000, 3))
    mu = x[:10].copy()
    mu[7] = mu[2]  # duplicate centre: all its points must go to 2
    eta, rho, tau = float_ref.km_stats(x, mu, chunk=333)
    lab = np.argmin(cdist(x, mu, "sqeuclidean"), axis=1)
    assert eta[7] == 0
    assert np.array_equal(eta, np.bincount(lab, minlength=10))
    for k in range(10):
        assert np.allclose(rho[k], x[lab == k].sum(0))
        assert np.allclose(tau[k], (x[lab == k] ** 2).sum(0))


def test_chunking_does_not_change_results():
    x = scenes.blobs(k=4, n=5000, seed=2).points
    a = float_ref.fit(x, 6, 3, 3, chunk=8192)
    b = float_ref.fit(x, 6, 3, 3, chunk=777)
    assert np.allclose(a.params.mu, b.params.mu, rtol=1e-12, atol=1e-12)
    assert np.allclose(a.loglik, b.loglik, rtol=1e-12)


def test_recovers_known_blobs():
    b = scenes.blobs(k=4, n=8000, seed=3, shuffle=False, equal=True)  # one initial mean per blob
    res = float_ref.fit(b.points, 4, 10, 25)
    order = [int(np.argmin(np.linalg.norm(res.params.mu - m, axis=1))) for m in b.truth.mu]
    assert sorted(order) == [0, 1, 2, 3]
    sig = np.sqrt(b.truth.var)
    assert np.all(np.abs(res.params.mu[order] - b.truth.mu) < 0.05 * sig.max() + 3 * sig / np.sqrt(500))
    assert np.allclose(res.params.var[order], b.truth.var, rtol=0.15)
    assert np.allclose(res.params.pi[order], b.truth.pi, atol=0.01)
    # EM never decreases the likelihood (up to round-off)
    em = [ll for a, ll in zip(res.algs, res.loglik, strict=True) if a == "em"]
    assert np.all(np.diff(em) > -1e-9)


def test_empty_component_keeps_mean_and_dies_in_em():
    x = scenes.blobs(k=3, n=3000, seed=4).points
    p = float_ref.kmeans_params(float_ref.initial_means(x, 4))
    p.mu[3] = [1e3, 1e3, 1e3]  # nobody is near this centre
    eta, rho, tau = float_ref.km_stats(x, p.mu)
    q, empty = update_params(eta, rho, tau, p, reg=1e-6)
    assert empty.tolist() == [False, False, False, True]
    assert np.array_equal(q.mu[3], p.mu[3]) and q.pi[3] == 0
    eta, rho, tau, ll = float_ref.em_stats(x, q)
    assert eta[3] == 0 and np.isfinite(ll)
    q2, empty2 = update_params(eta, rho, tau, q, reg=1e-6)
    assert empty2[3] and np.all(np.isfinite(q2.var))


def test_collapsing_variance_is_floored_by_reg():
    rng = np.random.default_rng(5)
    x = np.column_stack([rng.normal(size=2000), rng.normal(size=2000), np.zeros(2000)])  # a perfect plane
    res = float_ref.fit(x, 4, 3, 5, reg=1e-6)
    assert np.all(res.params.var[:, 2] >= 1e-6) and np.all(np.isfinite(res.loglik))


def test_tol_stops_early():
    x = scenes.blobs(k=3, n=3000, seed=6).points
    res = float_ref.fit(x, 3, 5, 50, tol=1e-6)
    assert res.algs.count("em") < 50


def test_random_init_starts_both_models_from_the_same_points():
    from pymodel.core import fixed

    x = scenes.blobs(k=3, n=2000, seed=8).points
    p = float_ref.initial_params(x, 5, "random", seed=4, km_iters=0)
    q = float_ref.initial_params(x, 5, "random", seed=4, km_iters=0)
    assert np.array_equal(p.mu, q.mu) and all(any(np.array_equal(m, r) for r in x) for m in p.mu)
    assert np.allclose(p.var, x.var(axis=0) / 5 ** (2 / 3))
    a = float_ref.fit(x, 5, 0, 5, init="random", seed=4)
    b = fixed.fit(x, 5, "exp5", 0, 5, init="random", seed=4)
    assert a.algs == b.algs == ["em"] * 5
    assert abs(a.loglik[-1] - b.loglik[-1]) < 0.2
    with pytest.raises(ValueError):
        float_ref.initial_params(x, 5, "kmeans++")
