"""DDR images: byte-level layout of docs/numerics.md section 9, and round trips."""

from __future__ import annotations

import numpy as np
import pytest

from pymodel.core import ip, layout, spec


def test_exp5_point_and_param_bytes():
    pr = spec.preset("exp5")
    b = layout.pack_points(pr, np.array([[1, -2, 127], [-128, 0, 5]]))
    assert b == bytes([1, 0xFE, 127, 0, 0x80, 0, 5, 0])
    fp = ip.FixedParams(mu=np.array([[-1, 2, 3]]), rstd=np.array([[4, 5, 255]]), w=np.array([200]))
    assert layout.pack_params(pr, fp) == bytes([0xFF, 2, 3, 4, 5, 255, 200, 0])


def test_exp2_uses_16_bit_elements():
    pr = spec.preset("exp2")
    assert layout.pack_points(pr, np.array([[-2, 258, 0]])) == bytes([0xFE, 0xFF, 2, 1, 0, 0, 0, 0])
    with pytest.raises(ValueError):
        layout.pack_points(pr, np.array([[40000, 0, 0]]))


@pytest.mark.parametrize("name", spec.fixed_preset_names())
def test_roundtrips(name, rng):
    pr = spec.preset(name)
    z = rng.integers(-(1 << (pr.bw_z - 1)), 1 << (pr.bw_z - 1), size=(50, 3))
    assert np.array_equal(layout.unpack_points(pr, layout.pack_points(pr, z)), z)
    fp = ip.FixedParams(mu=rng.integers(-(1 << (pr.bw_mu - 1)), 1 << (pr.bw_mu - 1), size=(7, 3)),
                           rstd=rng.integers(1, pr.rstd_max + 1, size=(7, 3)),
                           w=rng.integers(0, pr.w_max + 1, size=7))
    data = layout.pack_params(pr, fp)
    assert len(data) == 7 * pr.param_bytes
    back = layout.unpack_params(pr, data)
    assert np.array_equal(back.mu, fp.mu) and np.array_equal(back.rstd, fp.rstd)
    assert np.array_equal(back.w, fp.w)


def test_stats_block():
    st = ip.Stats(eta=np.array([5, 1 << 40]), rho=np.array([[-1, 2, 3], [4, 5, -(1 << 50)]]),
                     tau=np.array([[1, 2, 3], [4, 5, (1 << 62)]]), dropped=3, points=99)
    data = layout.pack_stats(st)
    assert len(data) == spec.preset("exp5").stats_block_bytes(2)
    assert data[:8] == (5).to_bytes(8, "little") and data[128:136] == (3).to_bytes(8, "little")
    assert layout.unpack_stats(data, 2).equal(st)
    with pytest.raises(ValueError):
        layout.unpack_stats(data, 3)
