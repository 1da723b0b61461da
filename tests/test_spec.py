"""The numeric specification: Table I widths, static bounds, LUT contents, generated artefacts."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import norm

from pymodel.core import spec

DOCS = Path(__file__).resolve().parent.parent / "docs" / "numerics.md"

# Table I of the paper (z, pi, mu, RStd, g, r), typed from the paper, not from spec.json
TABLE_I = {
    "exp2": (16, 16, 16, 16, 16, 16),
    "exp3": (8, 8, 8, 8, 8, 8),
    "exp4": (16, 8, 8, 8, 16, 8),
    "exp5": (8, 8, 8, 8, 16, 8),
    "exp6": (16, 8, 8, 8, 8, 8),
}


@pytest.mark.parametrize("name", sorted(TABLE_I))
def test_presets_follow_table_i(name):
    p = spec.preset(name)
    assert (p.bw_z, p.bw_pi, p.bw_mu, p.bw_rstd, p.bw_g, p.bw_r) == TABLE_I[name]
    assert (p.bw_u, p.bw_phi, p.bw_s) == (16, 16, 24)  # Section III-B
    assert p.bw_stat >= 32


def test_default_is_exp5_and_exp1_is_float():
    assert spec.preset().name == "exp5"
    assert spec.preset("exp1").is_float
    with pytest.raises(spec.InputError, match="unknown preset"):
        spec.preset("exp9")


@pytest.mark.parametrize("name", sorted(TABLE_I))
def test_static_bounds_hold(name):
    """Re-derive the overflow proofs with Python integers at the extreme inputs."""
    p = spec.preset(name)
    n_max = 1 << p.log2_n_max
    zmin = -(1 << (p.bw_z - 1))
    # s: K_MAX saturated g's
    assert p.k_max * p.g_max < 1 << p.bw_s
    # accumulators at N_MAX points of the extreme coordinate, full responsibility
    assert n_max * p.r_one < 1 << p.acc_eta
    assert n_max * p.r_one * abs(zmin) <= 1 << (p.acc_rho - 1)
    assert n_max * ((p.r_one * zmin * zmin) >> p.sh_tau) < 1 << p.acc_tau
    assert p.acc_tau <= 63 and p.acc_rho <= 63
    # the d * RStd and A * Phi products fit int64 (and the widths the RTL declares)
    dmax = (1 << (p.bw_z - 1)) + (((1 << (p.bw_mu - 1)) << p.sh_mu))
    assert dmax * p.rstd_max < 1 << 63
    assert ((1 << p.bw_A) - 1) * ((1 << p.bw_Phi) - 1) < 1 << 63
    # K-means distance width: three terms, each scaled by up to 4^axis_shift_max (KM_SHIFT)
    assert 3 * dmax * dmax * 4**p.axis_shift_max < 1 << p.bw_dist
    # A: the exact product W R0 R1 R2, shifted by sh_A_max, fits bw_A bits (so A_SHIFT = sh_A_max never saturates)
    assert (p.w_max * p.rstd_max**3 + ((1 << p.sh_A_max) >> 1)) >> p.sh_A_max < 1 << p.bw_A


@pytest.mark.parametrize("name", sorted(TABLE_I))
def test_rstd_spans_the_grid_down_to_sigma_min(name):
    """RStd code 1 is sigma = half the grid (a quarter when RStd has fewer bits than z); the largest
    code is sigma_min (docs/numerics.md section 2)."""
    p = spec.preset(name)
    broadest = 2.0 ** (p.bw_z - 1) if p.bw_rstd >= p.bw_z else 2.0 ** (p.bw_z - 2)
    assert 2.0**p.f_rstd / 1 == broadest
    assert p.sigma_min == pytest.approx(broadest / p.rstd_max)
    if p.bw_rstd == p.bw_z:  # as many RStd bits as grid bits: half a grid unit
        assert p.sigma_min == pytest.approx(0.5, rel=1e-2)


def test_phi_lut_contents_match_the_gaussian():
    p = spec.preset("exp5")
    lut = spec.phi_lut("exp5")
    assert lut.shape == (p.lut_size,)
    centres = (np.arange(p.lut_size) + 0.5) / (1 << p.lut_index_frac)
    want = np.floor(norm.pdf(centres) * (1 << p.f_phi) + 0.5)
    assert np.array_equal(lut, want.astype(np.int64))
    assert lut.max() < 1 << p.bw_phi
    assert np.all(np.diff(lut) <= 0)
    assert lut[0] == round(norm.pdf(0.5 / 64) * 2**17)


def test_verilog_header_and_hex():
    text = spec.verilog_header("exp5")
    p = spec.preset("exp5")
    for key, val in (("BW_Z", p.bw_z), ("BW_G", p.bw_g), ("SH_G", p.sh_g), ("R_ONE", p.r_one)):
        assert f"localparam integer {key} = {val};" in text
    hexlines = spec.phi_lut_hex("exp5").split()
    assert len(hexlines) == p.lut_size
    assert int(hexlines[0], 16) == spec.phi_lut("exp5")[0]
    with pytest.raises(ValueError):
        spec.verilog_header("exp1")


def test_docs_embed_the_current_table():
    assert spec.markdown_table() in DOCS.read_text(), "docs/numerics.md is stale: paste `game spec --markdown`"


def test_layout_sizes():
    p = spec.preset("exp5")
    assert (p.point_bytes, p.param_bytes, p.stat_record_bytes) == (4, 8, 64)
    assert spec.preset("exp2").param_bytes == 16
    assert p.stats_block_bytes(128) == 129 * 64
    assert math.log2(spec.raw()["limits"]["addr_align"]).is_integer()


def test_committed_phi_table_is_current():
    rtl = Path(__file__).resolve().parent.parent / "rtl" / "phi_lut.vh"
    assert rtl.read_text() == spec.phi_lut_verilog(), "rtl/phi_lut.vh is stale: game spec --phi-vh > rtl/phi_lut.vh"
