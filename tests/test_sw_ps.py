"""The C reference of the PS step (sw/src/game_ps.c) against pymodel, bit for bit: UpdateParam
(every float64 of pi, mu, var and the empty mask) and the parameter block with its settings (every
code, A_SHIFT, the g fraction), on random statistics blocks of every fixed-point preset and through
whole fits on real clouds, where the C functions replace pymodel's for every pass."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from pymodel.core import fixed, spec
from pymodel.core.ip import Stats
from pymodel.core.update import Params
from pymodel.hw import psref

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None, reason="no C compiler")
FIXED = [p.name for p in psref.fixed_presets()]


@pytest.fixture(scope="module")
def cref(tmp_path_factory):
    return psref.CRef(psref.build(tmp_path_factory.mktemp("sw")))


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


def test_presets_header_is_current():
    assert psref.PRESETS_H.read_text() == psref.c_presets(), "stale: game spec --c-presets > sw/include/game_presets.h"


def test_pairwise_sum_is_numpys(cref, rng):
    """The order of a sum over components is numpy's (a plain loop differs in the last bits)."""
    for _ in range(2000):
        n = int(rng.integers(0, 600))
        a = rng.random(n) * 10.0 ** rng.integers(-6, 7, n)
        assert same_bits(cref.pairwise_sum(a), a.sum()), n


def random_block(pr, k, rng):
    """Statistics of K components as the IP would write them: masses from empty to 2000 points, means
    anywhere on the grid, variances from 0 (a single repeated point) to wide."""
    eta = rng.integers(0, 2000 * pr.r_one, k)
    eta = np.where(rng.random(k) < 0.15, rng.integers(0, pr.r_one + 1, k), eta)  # empty and just-live ones
    mu = rng.uniform(-120, 120, (k, 3))
    spread = rng.uniform(0, 60, (k, 3)) * rng.random((k, 3)) ** 4
    rho = np.round(eta[:, None] * mu).astype(np.int64)
    tau = np.round(eta[:, None] * (mu**2 + spread) / (1 << pr.sh_tau)).astype(np.int64)
    return Stats(eta=eta, rho=rho, tau=tau, dropped=0, points=int(eta.sum() // pr.r_one))


@pytest.mark.parametrize("name", FIXED)
def test_random_blocks(cref, rng, name):
    pr = spec.preset(name)
    for trial in range(150):
        k = int(rng.integers(1, 129))
        st = random_block(pr, k, rng)
        prev = Params(pi=np.full(k, 1.0 / k), mu=rng.uniform(-120, 120, (k, 3)), var=rng.uniform(0.05, 20, (k, 3)))
        reg = rng.uniform(0, 1e-2, 3)
        floor = np.full(3, 1 / 12) if trial % 2 else rng.uniform(0, 0.5, 3)
        a, ea = fixed.stats_to_params(pr, st, prev, reg, floor)
        b, eb = cref.update_params(pr, st, prev, reg, floor)
        assert np.array_equal(ea, eb)
        for f in ("pi", "mu", "var"):
            assert same_bits(getattr(a, f), getattr(b, f)), (trial, f)
        qa, qb = fixed.quantize_params(pr, a, ea), cref.quantize_params(pr, b, eb)
        assert qa.same_as(qb), (trial, qa.a_shift, qb.a_shift, qa.g_frac, qb.g_frac)


def test_all_empty_and_single_component(cref):
    pr = spec.preset("exp5")
    prev = Params(pi=np.array([0.5, 0.5]), mu=np.zeros((2, 3)), var=np.ones((2, 3)))
    st = Stats(eta=np.array([0, pr.r_one - 1]), rho=np.zeros((2, 3), np.int64), tau=np.zeros((2, 3), np.int64),
               dropped=0, points=0)
    a, ea = fixed.stats_to_params(pr, st, prev, 0.0, 1 / 12)
    b, eb = cref.update_params(pr, st, prev, 0.0, 1 / 12)
    assert ea.all() and eb.all() and same_bits(a.pi, b.pi) and same_bits(a.var, b.var)
    assert fixed.quantize_params(pr, a, ea).same_as(cref.quantize_params(pr, b, eb))  # no live A, the preset's g
    one = Params(pi=np.array([1.0]), mu=np.array([[3.25, -7.5, 0.5]]), var=np.array([[0.0, 1e-9, 4.0]]))
    assert fixed.quantize_params(pr, one).same_as(cref.quantize_params(pr, one))


def test_bad_arguments(cref):
    pr = spec.preset("exp5")
    p = Params(pi=np.zeros(0), mu=np.zeros((0, 3)), var=np.zeros((0, 3)))
    with pytest.raises(ValueError, match="returned -1"):
        cref.quantize_params(pr, p)


def _with_c(monkeypatch, cref):
    """pymodel.core.fixed, its PS steps replaced by the C reference."""
    def update(pr, st, prev, reg_grid, floor_grid=None):
        floor = fixed.FLOOR_RULES[fixed.FLOOR_RULE](pr) if floor_grid is None else floor_grid
        return cref.update_params(pr, st, prev, reg_grid, floor)

    def quantize(pr, p, empty=None, g_rule="sigma1", km_shift=(0, 0, 0), a_rule="smallest"):
        assert g_rule == "sigma1" and a_rule == "smallest", "the C reference implements the spec's rules"
        return cref.quantize_params(pr, p, empty, km_shift)

    monkeypatch.setattr(fixed, "stats_to_params", update)
    monkeypatch.setattr(fixed, "quantize_params", quantize)


@pytest.mark.parametrize("cloud,name,k", [("bunny", "exp5", 32), ("bunny", "exp2", 16), ("tum", "exp6", 24)])
def test_whole_fit_on_real_clouds(cref, monkeypatch, request, cloud, name, k):
    """10 K-means + 15 EM passes on a real cloud: with the C PS step every parameter block the IP
    would be given, and the final map, are the same bits as with pymodel's."""
    from pymodel.apps import scenes

    if cloud == "bunny":
        pts = request.getfixturevalue("bunny")
    else:
        if not scenes.shared_data_dir():
            pytest.skip("../shared/data missing")
        pts = scenes.load_scene("tum-fr3")
    pts = pts[:: max(1, pts.shape[0] // 6000)]
    ref = fixed.fit(pts, k, name, 10, 15, keep_stats=True, track_ll=False)
    with monkeypatch.context() as m:
        _with_c(m, cref)
        got = fixed.fit(pts, k, name, 10, 15, keep_stats=True, track_ll=False)
    assert len(got.params_hw) == len(ref.params_hw) == 25
    for i, (a, b) in enumerate(zip(ref.params_hw, got.params_hw, strict=True)):
        assert a.same_as(b), f"pass {i}"
    for i, (a, b) in enumerate(zip(ref.stats, got.stats, strict=True)):
        assert a.equal(b), f"pass {i}"
    for f in ("pi", "mu", "var"):
        assert same_bits(getattr(ref.params, f), getattr(got.params, f)), f


def test_g_fraction_raised_where_eq10_leaves_a_component_at_zero(cref):
    """Exp2 (16-bit RStd): a heavy, narrow component and a light, broad one whose g at one sigma lie
    24 bits apart. Eq. 10 alone rounds the broad one's to 0; the spec's rule takes the smallest
    fraction at which it is 1 code (docs/numerics.md section 8), in C as in Python; where the probes
    fit in g's bits the raise changes nothing."""
    from pymodel.core import ip

    pr = spec.preset("exp2")
    wide = Params(pi=np.array([0.9, 0.1]), mu=np.array([[0.0, 0, 0], [5000.0, 0, 0]]),
                  var=np.array([[1.0, 1.0, 1.0], [16384.0] * 3]))
    fp = fixed.quantize_params(pr, wide)
    plain = fixed.choose_g_frac(pr, fp, "sigma1-eq10")
    assert fp.g_frac == fixed.g_frac_cover(pr, fp) > plain
    probe = fixed.g_probe_values(pr, fp, 1)
    g_at = [int(ip.rshift_round(int(round(v * 2.0 ** (ip.a_frac(pr, fp) + pr.f_Phi))), ip.g_shift(pr, fp)))
            for v in probe]
    assert min(g_at) == 1 and max(g_at) > pr.g_max  # the broad one just covered, the narrow one saturates
    assert fp.same_as(cref.quantize_params(pr, wide))
    near = Params(pi=np.array([0.6, 0.4]), mu=np.zeros((2, 3)), var=np.array([[100.0] * 3, [400.0] * 3]))
    fq = fixed.quantize_params(pr, near)
    assert fq.g_frac == fixed.choose_g_frac(pr, fq, "sigma1-eq10") and fq.same_as(cref.quantize_params(pr, near))
