"""The bit-exact integer model: against an independent scalar reimplementation of
docs/numerics.md, exact K-means, the edge paths, and the float reference."""

from __future__ import annotations

import numpy as np
import pytest
import scalar_ref
from scipy.spatial.distance import cdist

from pymodel.apps import scenes
from pymodel.core import fixed, float_ref, ip, spec
from pymodel.core.quant import Grid
from pymodel.core.update import Params

FIXED = spec.fixed_preset_names()


def random_params(pr, rng, k, extremes=True):
    lo, hi = -(1 << (pr.bw_mu - 1)), (1 << (pr.bw_mu - 1)) - 1
    mu = rng.integers(lo, hi + 1, size=(k, 3))
    # sigma from half a unit to a third of the range of an 8-bit grid (scaled to this grid)
    sigma = np.exp(rng.uniform(np.log(0.5), np.log(40.0), size=(k, 3))) * 2.0 ** (pr.bw_z - 8)
    rstd = np.clip(np.round(2.0**pr.f_rstd / sigma), 1, pr.rstd_max).astype(np.int64)
    w = rng.integers(0, pr.w_max + 1, size=k)
    if extremes and k >= 4:
        mu[0] = hi
        mu[1] = lo
        rstd[2] = pr.rstd_max
        rstd[3] = 1
        w[2] = pr.w_max
        w[3] = 0  # an inactive component
    # A_SHIFT beyond sh_A_max too (the IP clamps it); KM_SHIFT anywhere in its range
    a_sh = int(rng.integers(0, pr.sh_A_max + 3))
    km = tuple(int(v) for v in rng.integers(0, pr.axis_shift_max + 1, 3))
    fp = ip.FixedParams(mu=mu, rstd=rstd, w=w, a_shift=a_sh, km_shift=km)
    fp.g_frac = fixed.choose_g_frac(pr, fp) if w.any() else fixed.g_frac_range(pr, fp)[1]
    return fp


def random_points(pr, rng, n, fp):
    lo, hi = -(1 << (pr.bw_z - 1)), (1 << (pr.bw_z - 1)) - 1
    # half near the centres (non-trivial g), a quarter anywhere, a quarter at the range limits
    which = rng.integers(0, fp.k, n // 2)
    sigma = 2.0**pr.f_rstd / fp.rstd[which]
    near = (fp.mu[which] << pr.sh_mu) + np.round(rng.normal(size=(n // 2, 3)) * 1.5 * sigma).astype(np.int64)
    anyw = rng.integers(lo, hi + 1, (n // 4, 3))
    edge = rng.choice([lo, hi], size=(n - n // 2 - n // 4, 3))
    return np.clip(np.vstack([near, anyw, edge]), lo, hi).astype(np.int64)


def test_rshift_round_matches_python(rng):
    x = rng.integers(0, 1 << 40, 500)
    for sh in (0, 1, 5, 17):
        assert ip.rshift_round(x, sh).tolist() == [scalar_ref.rnd(int(v), sh) for v in x]
    shs = rng.integers(0, 30, 500)
    assert ip.rshift_round(x, shs).tolist() == [scalar_ref.rnd(int(v), int(s)) for v, s in zip(x, shs, strict=True)]
    assert ip.rshift_round(np.array([3]), -2).tolist() == [12]


@pytest.mark.parametrize("alg", ["em", "km"])
@pytest.mark.parametrize("name", FIXED)
def test_pass_matches_scalar_reference(name, alg, rng):
    pr = spec.preset(name)
    fp = random_params(pr, rng, 6)
    z = random_points(pr, rng, 120, fp)
    got = ip.run_pass(pr, z, fp, alg, chunk=37)
    eta, rho, tau, dropped = scalar_ref.run_pass(pr, z.tolist(), fp.mu.tolist(), fp.rstd.tolist(),
                                                 fp.w.tolist(), alg, fp.g_frac, fp.a_shift, fp.km_shift)
    want = ip.Stats(eta=np.array(eta), rho=np.array(rho), tau=np.array(tau), dropped=dropped,
                       points=z.shape[0])
    assert got.equal(want), got.mismatches(want)[:10]
    if alg == "em":
        assert got.eta[3] == 0  # W = 0: inactive
        assert np.any(got.eta > 0)


@pytest.mark.parametrize("name", FIXED)
def test_intermediate_values_stay_in_their_widths(name, rng):
    pr = spec.preset(name)
    fp = random_params(pr, rng, 16)
    z = random_points(pr, rng, 2000, fp)
    g = ip.calprob_em(pr, z, fp)
    assert g.min() >= 0 and g.max() <= pr.g_max
    s = g.sum(axis=1)
    assert s.max() < 1 << pr.bw_s
    r, dropped = ip.allocate_em(pr, g)
    assert r.min() >= 0 and r.max() <= pr.r_one
    assert np.array_equal(dropped, s == 0)
    assert np.all(r[dropped] == 0)
    d = ip.calprob_km(pr, z, fp.mu, (pr.axis_shift_max,) * 3)
    assert d.max() < 1 << pr.bw_dist


@pytest.mark.parametrize("name", ["exp5", "exp2"])
def test_responsibilities_sum_to_one(name, rng):
    """Each kept point hands out 1.0 = 2^bw_r in total, up to one rounding per component."""
    pr = spec.preset(name)
    k = 16
    g = rng.integers(0, pr.g_max + 1, size=(3000, k)) >> rng.integers(0, pr.bw_g, size=(3000, k))
    r, dropped = ip.allocate_em(pr, g)
    tot = r[~dropped].sum(axis=1)
    assert np.all(np.abs(tot - (1 << pr.bw_r)) <= k / 2 + 1)


def test_kmeans_is_exact_nearest_centre_of_quantized_points(room_small):
    pr = spec.preset("exp5")
    grid = Grid.fit(room_small, pr.bw_z)
    assert len(set(grid.fl)) > 1, "the room's axes should get different steps (the case KM_SHIFT exists for)"
    z = grid.quantize_points(room_small)
    k = 32
    mu = z[(np.arange(k) * z.shape[0]) // k].copy()
    mu[5] = mu[4]  # a tie: index 4 must win
    mu[6] = [127, 127, 127]  # far from everything: equal-weight Gaussians would all underflow here
    r = ip.allocate_km(pr, ip.calprob_km(pr, z, mu, grid.km_shift))
    lab = np.argmax(r, axis=1)
    # nearest in metres: the grid's own metre scale per axis, not its units
    lsb = grid.lsb_m
    want = np.argmin(cdist(z * lsb, mu * lsb, "sqeuclidean"), axis=1)
    assert np.array_equal(lab, want)
    assert not np.any(lab == 5)
    assert np.all(r.sum(axis=1) == pr.r_one)


def test_far_point_is_counted_and_goes_to_its_nearest_component():
    """A point far from every Gaussian (every g rounds to 0) is counted, and goes wholly to the
    component nearest in units of sigma, not the nearest in metres (docs/numerics.md section 4)."""
    pr = spec.preset("exp5")
    # component 0: narrow (sigma 2 units) at the origin; component 1: broad in x (sigma 32) at x = 40
    fp = fixed.FixedParams(mu=np.array([[0, 0, 0], [40, 0, 0]]), rstd=np.array([[64, 64, 64], [4, 64, 64]]),
                           w=np.array([255, 255]))
    fp.g_frac = fixed.choose_g_frac(pr, fp)
    far = np.array([[-120, 0, 0]])  # 60 sigma from component 0, 5 sigma (in x) from component 1
    z = np.array([[1, 0, 0], [41, 1, 0]])
    g = ip.calprob_em(pr, far, fp)
    assert g.sum() == 0  # far: every g rounds to 0
    st = ip.run_pass(pr, np.vstack([z, far]), fp, "em")
    base = ip.run_pass(pr, z, fp, "em")
    assert st.dropped == 1 and base.dropped == 0
    assert st.eta[0] == base.eta[0] and st.eta[1] == base.eta[1] + pr.r_one  # all of it, to component 1
    assert np.array_equal(st.rho[1] - base.rho[1], pr.r_one * far[0])
    assert np.array_equal(st.tau[1] - base.tau[1], pr.r_one * far[0] ** 2)


def test_far_point_with_no_live_component_contributes_nothing():
    pr = spec.preset("exp5")
    fp = fixed.FixedParams(mu=np.zeros((2, 3), np.int64), rstd=np.full((2, 3), 64), w=np.array([0, 0]))
    st = ip.run_pass(pr, np.array([[3, 3, 3], [100, 0, 0]]), fp, "em")
    assert st.dropped == 2 and np.all(st.eta == 0) and np.all(st.rho == 0)


@pytest.mark.parametrize("name", FIXED)
def test_far_word_is_the_l1_distance_in_sigma(name, rng):
    """L = sum of the three clamped table indices: sum_j min(|u_j|, 8) in units of sigma/64, to within one
    index per axis (the index truncates |u|); dead components (w = 0) read 2^bw_l - 1."""
    pr = spec.preset(name)
    fp = random_params(pr, rng, 6)
    z = random_points(pr, rng, 300, fp)
    far = ip.calprob_far(pr, z, fp)
    live = fp.w > 0
    assert np.all(far[:, ~live] == pr.l_dead) and np.all(far[:, live] < pr.l_dead)
    d = z[:, None, :] - (fp.mu[None] << pr.sh_mu)
    u = np.abs(d) * fp.rstd[None] * 2.0 ** (-pr.f_rstd)  # |u| in sigma
    step = 2.0 ** -pr.lut_index_frac
    exact = np.minimum(u, (pr.lut_size - 1) * step).sum(axis=2) / step
    err = far[:, live] - exact[:, live]
    half_u = 0.5 * 2.0 ** (-pr.f_u) / step  # u rounds half up (sh_u > 0): half of u's LSB, in index steps
    assert np.all(err <= 3 * half_u + 1e-9) and np.all(err > -3 - 3 * half_u - 1e-9)



def test_chunking_is_exact(room_small):
    pr = spec.preset("exp5")
    res = fixed.fit(room_small, 16, "exp5", 2, 2, keep_stats=True, track_ll=False)
    z = res.grid.quantize_points(room_small)
    for st, hw, alg in zip(res.stats, res.params_hw, res.algs, strict=True):
        assert ip.run_pass(pr, z, hw, alg, chunk=1000).equal(st)


def test_empty_component_dies_and_stays_dead():
    b = scenes.blobs(k=3, n=3000, seed=4)
    pr = spec.preset("exp5")
    grid = Grid.fit(b.points, pr.bw_z)
    z = grid.quantize_points(b.points)
    corners = np.array([[x, y, w] for x in (-128, 127) for y in (-128, 127) for w in (-128, 127)])
    far = corners[np.argmax(cdist(corners, z).min(axis=1))]  # the corner farthest from every point
    mu = np.vstack([grid.to_grid(b.truth.mu), far]).astype(float)  # one centre per blob + one far away
    hw = fixed.km_fixed_params(pr, mu)
    st = ip.run_pass(pr, z, hw, "km")
    p0 = Params(pi=np.full(4, 0.25), mu=mu, var=np.ones((4, 3)))
    p, empty = fixed.stats_to_params(pr, st, p0, 0.0)
    assert empty.tolist() == [False, False, False, True] and p.pi[3] == 0
    hw = fixed.quantize_params(pr, p, empty)
    assert hw.w[3] == 0 and np.all(hw.w[:3] >= 1)
    st = ip.run_pass(pr, z, hw, "em")
    assert st.eta[3] == 0 and np.all(st.rho[3] == 0)


def test_quantize_params_rules():
    pr = spec.preset("exp5")
    p = Params(pi=np.array([0.5, 0.25, 1e-6, 0.0]), mu=np.array([[0.4, -0.6, 300.0]] * 4),
               var=np.array([[1.0, 1e-9, 1e9]] * 4))
    q = fixed.quantize_params(pr, p, np.array([False, False, False, True]))
    assert q.w.tolist() == [255, 128, 1, 0]
    assert q.mu[0].tolist() == [0, -1, 127]  # round half up, saturate (the -0.6 rounds to -1)
    assert q.rstd[0].tolist() == [128, 255, 1]  # 2^7 / sigma, clamped to [1, 255]
    lo, hi = fixed.g_frac_range(pr, q)
    assert lo <= q.g_frac <= hi
    assert q.a_shift == 0  # an 8-bit preset's exact product fits A's 32 bits


@pytest.mark.parametrize("name", FIXED)
def test_a_shift_is_the_smallest_that_does_not_saturate(name, rng):
    pr = spec.preset(name)
    fp = random_params(pr, rng, 12)
    a = fixed.choose_a_shift(pr, fp)
    live = [v for v, w in zip(ip.amp_products(fp), fp.w, strict=True) if w > 0]
    assert 0 <= a <= pr.sh_A_max
    assert max(live) >> a < 1 << pr.bw_A  # nothing saturates
    if a > 0:
        assert max(live) >> (a - 1) >= 1 << pr.bw_A  # one less would
    fp.a_shift = a
    amp = ip.amplitude(pr, fp)
    assert amp.max() <= (1 << pr.bw_A) - 1 and amp[fp.w > 0].min() >= 0


def test_broad_light_components_keep_their_amplitude():
    """Exp2 (16-bit RStd, 64-bit product): a broad component of small weight beside a thin wall must
    not round to A = 0, which a fixed shift of sh_A_max did (every point near it was then dropped)."""
    pr = spec.preset("exp2")
    sig = np.array([[4000.0] * 3, [40.0, 3000.0, 3000.0]])  # grid units: 6 % and 0.06 % of the grid
    p = Params(pi=np.array([0.02, 0.98]), mu=np.zeros((2, 3)), var=sig**2)
    q = fixed.quantize_params(pr, p)
    assert q.a_shift < pr.sh_A_max
    assert np.all(ip.amplitude(pr, q) > 0)
    fixed_shift = ip.FixedParams(mu=q.mu, rstd=q.rstd, w=q.w, a_shift=pr.sh_A_max)
    assert ip.amplitude(pr, fixed_shift)[0] == 0  # what the old rule did


@pytest.mark.parametrize("name", FIXED)
def test_no_variance_below_one_cell_of_quantisation_noise(name):
    """UpdateParam's floor (docs/numerics.md section 8): no variance below Delta^2 / 12 per axis, the
    noise of a point known only to lie somewhere in its grid cell."""
    pr = spec.preset(name)
    pts = np.repeat(np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.25], [2.0, 2.0, 2.0]]), 200, axis=0)
    pts = pts + np.random.default_rng(1).normal(0, 1e-4, pts.shape) * np.array([1, 1, 0])  # z: flat
    res = fixed.fit(pts, 3, name, 3, 4, track_ll=False)
    floor = res.grid.lsb_m**2 / 12.0
    assert res.extra["var_floor_m2"] == pytest.approx(floor.tolist())
    assert np.all(res.params.var >= floor * (1 - 1e-12))
    # the flat axis sits on the floor (or on reg_covar's 1e-6 m^2 where that is higher: 16-bit grids)
    assert np.allclose(res.params.var[:, 2], np.maximum(floor[2], float_ref.REG_COVAR), rtol=1e-6)
    other = fixed.fit(pts, 3, name, 3, 4, track_ll=False, floor_rule="rstd")
    assert np.all(other.params.var >= fixed.yardstick_floor_m(pr, other.grid) * (1 - 1e-12))


def test_wide_preset_tracks_float_closely():
    """exp2 (16-bit everywhere) on well-separated blobs: same map as float64 within stated tolerances."""
    b = scenes.blobs(k=6, n=6000, seed=0, shuffle=False, equal=True)  # one initial mean per blob
    f = float_ref.fit(b.points, 6)
    x = fixed.fit(b.points, 6, "exp2")
    assert abs(x.loglik[-1] - f.loglik[-1]) < 0.005  # nats per point
    of = np.lexsort(f.params.mu.T)
    ox = np.lexsort(x.params.mu.T)
    assert np.abs(x.params.mu[ox] - f.params.mu[of]).max() < 0.02  # metres (blob sigmas are 5-20 cm)
    assert np.allclose(x.params.pi[ox], f.params.pi[of], atol=0.01)
    assert np.allclose(x.params.var[ox], f.params.var[of], rtol=0.05)


def test_exp5_within_tolerance_of_float_on_room(room_small):
    f = float_ref.fit(room_small, 32)
    x = fixed.fit(room_small, 32, "exp5")
    assert x.algs == f.algs == ["km"] * 10 + ["em"] * 25
    assert abs(x.loglik[-1] - f.loglik[-1]) < 0.15  # docs/numerics.md, "Accuracy"
    assert x.dropped[-1] < 0.005 * room_small.shape[0]


def test_exp5_within_tolerance_of_float_on_bunny(bunny):
    pts = bunny[::2]
    f = float_ref.fit(pts, 64)
    x = fixed.fit(pts, 64, "exp5")
    assert abs(x.loglik[-1] - f.loglik[-1]) < 0.1
