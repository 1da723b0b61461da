"""Eq. 10 and the point grid."""

from __future__ import annotations

import numpy as np
import pytest

from pymodel.quant import Grid, choose_fl, quant_error, quantize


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
    assert np.abs(g.from_grid(z) - x).max() <= 0.5 * g.lsb_m + 1e-12
    assert np.allclose(g.offset, 0.5 * (x.min(0) + x.max(0)))
