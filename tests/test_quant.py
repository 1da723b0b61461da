"""Eq. 10 and the point grid."""

from __future__ import annotations

import numpy as np
import pytest

from pymodel.core.quant import Grid, choose_fl, covering_fl, crowded_share, quant_error, quantize


def test_eq10_unit_range_signed():
    x = np.linspace(-0.99, 0.99, 1001)
    assert choose_fl(x, 8, signed=True) == 7


def test_eq10_is_a_local_and_global_minimum(rng):
    x = rng.normal(0, 2.5, 5000)
    fl = choose_fl(x, 8, signed=True)
    errs = {f: quant_error(x, 8, f, True) for f in range(-4, 16)}
    assert errs[fl] == min(errs.values())
    assert errs[fl] < errs[fl - 1] and errs[fl] <= errs[fl + 1]


def test_eq10_trades_saturation_for_resolution():
    # 999 points in [-1, 1] and one outlier at 100: Eq. 10 saturates the outlier
    x = np.concatenate([np.linspace(-1, 1, 999), [100.0]])
    fl = choose_fl(x, 8, signed=True)
    assert fl >= 5  # far finer than the no-saturation choice fl=0
    assert quantize(np.array([100.0]), 8, fl, True)[0] == 127


def test_eq10_rejects_bad_data():
    with pytest.raises(ValueError):
        choose_fl(np.array([]), 8, True)
    with pytest.raises(ValueError):
        choose_fl(np.array([1.0, np.nan]), 8, True)


def test_grid_roundtrip_within_half_lsb(rng):
    x = rng.uniform([-1, 2, 0], [4, 3, 2.5], size=(2000, 3))
    g = Grid.fit(x, 8)
    z = g.quantize_points(x)
    assert z.min() >= -128 and z.max() <= 127
    assert g.saturated(x) == 0
    assert np.all(np.abs(g.from_grid(z) - x).max(axis=0) <= 0.5 * g.lsb_m + 1e-12)
    assert np.allclose(g.offset, 0.5 * (x.min(0) + x.max(0)))


def test_grid_holds_every_point_at_the_finest_step_per_axis(rng):
    # widths 5 m, 1 m and 2.5 m: 8-bit steps of 2^-5, 2^-7 and 2^-6 m
    x = rng.uniform([-1, 2, 0], [4, 3, 2.5], size=(2000, 3))
    x[0], x[1] = [-1, 2, 0], [4, 3, 2.5]
    g = Grid.fit(x, 8)
    assert g.fl == (5, 7, 6)
    assert g.km_shift == (2, 0, 1)
    for j in range(3):  # one step finer would clip the axis' extremes
        finer = Grid(g.offset, tuple(f + (i == j) for i, f in enumerate(g.fl)), 8)
        assert finer.saturated(x) > 0
    assert g.saturated(x) == 0


def test_grid_axes_differ_by_at_most_shift_max():
    x = np.array([[0.0, 0.0, 0.0], [100.0, 0.01, 1.0]])  # a 100 m x 1 cm corridor
    g = Grid.fit(x, 8, shift_max=3)
    assert max(g.fl) - min(g.fl) == 3 and g.saturated(x) == 0
    flat = np.array([[0.0, 1.0, 5.0], [1.0, 1.0, 5.0]])  # two axes without extent
    g = Grid.fit(flat, 8, shift_max=2)
    assert g.fl[1] == g.fl[2] == g.fl[0] + 2


def test_covering_fl_is_eq10_restricted_to_no_saturation(rng):
    x = np.concatenate([rng.normal(0, 0.3, 999), [10.0]])  # one far point
    fl = covering_fl(x, 8)
    assert round(10.0 * 2**fl) <= 127  # the far point fits
    assert quantize(np.array([10.0]), 8, fl + 1, True)[0] == 127  # the next step clips it
    assert choose_fl(x, 8, signed=True) > fl  # unrestricted Eq. 10 would clip it
    with pytest.raises(ValueError):
        covering_fl(np.array([]), 8)


def test_crowded_share():
    z = np.vstack([np.zeros((90, 3), np.int64), np.arange(30).reshape(10, 3)])
    assert crowded_share(z, 4) == pytest.approx(0.9)  # 90 points in one cell, N/K = 25
    assert crowded_share(np.arange(300).reshape(100, 3), 4) == 0.0
