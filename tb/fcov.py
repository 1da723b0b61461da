"""Functional coverage of kmem_top's passes (`make coverage`): cocotb-coverage bins sampled by the
Python PS (tb/kmem_ps.py) on every pass, every STATUS read and every pause pattern it sets.

Only with $GAME_COVERAGE_DIR set (pymodel.hw.coverage sets it); each simulation process exports its
database to ``$GAME_COVERAGE_DIR/fcov-<pid>.yml`` after each sample, and `make coverage` merges them
and lists the bins never hit. The bins are the corners the RTL must survive: K = 1 and K = K_MAX,
N = 1 and large N, every fixed-point preset in both algorithms, ties in K-means, empty components,
far points, every error bit, and back-pressure or idles on every channel.
"""

from __future__ import annotations

import os

import numpy as np

from pymodel.core import ip, spec

DIR = os.environ.get("GAME_COVERAGE_DIR")
ENABLED = bool(DIR)
PRESETS = [p for p in spec.raw()["presets"] if not spec.preset(p).is_float]
N_BINS = ["1", "2..64", "65..4096", ">4096"]
STATUS_BITS = ["ERR_CFG", "ERR_RD", "ERR_WR", "REFUSED"]
CHANNELS = ["axi_ar", "axi_r", "axi_aw", "axi_w", "axi_b", "axil"]

if ENABLED:
    from cocotb_coverage.coverage import CoverCross, CoverPoint, coverage_db

    @CoverPoint("pass.k", xf=lambda s: s["k"], bins=["1", "between", "k_max"])
    @CoverPoint("pass.n", xf=lambda s: s["n"], bins=N_BINS)
    @CoverPoint("pass.preset", xf=lambda s: s["preset"], bins=PRESETS)
    @CoverPoint("pass.alg", xf=lambda s: s["alg"], bins=["km", "em"])
    @CoverCross("pass.alg_x_preset", items=["pass.alg", "pass.preset"])
    @CoverPoint("pass.km_tie", xf=lambda s: s["km_tie"], bins=[True])
    @CoverPoint("pass.empty_component", xf=lambda s: s["empty"], bins=[True])
    @CoverPoint("pass.far_points", xf=lambda s: s["far"], bins=[True])
    def _sample_pass(s):
        pass

    # several bits (channels) in one sample: inj=False lets one sample hit several bins
    @CoverPoint("status.bit", xf=lambda bits: bits, bins=STATUS_BITS, rel=lambda val, b: b in val, inj=False)
    def _sample_status(bits):
        pass

    @CoverPoint("stall.channel", xf=lambda chans: chans, bins=CHANNELS, rel=lambda val, b: b in val, inj=False)
    def _sample_stall(chans):
        pass


def _export() -> None:
    coverage_db.export_to_yaml(os.path.join(DIR, f"fcov-{os.getpid()}.yml"))


def _n_bin(n: int) -> str:
    return "1" if n == 1 else "2..64" if n <= 64 else "65..4096" if n <= 4096 else ">4096"


def sample_pass(pr, z: np.ndarray, fp: ip.FixedParams, alg: int, k_max: int, stats, dropped: int) -> None:
    """One pass: its K and N bins, preset and algorithm, and the corners its data hit."""
    if not ENABLED:
        return
    k, n = fp.k, z.shape[0]
    tie = False
    if alg and n * k <= 1 << 24:  # a K-means tie: some point equally near two centres
        d = np.sort(ip.calprob_km(pr, np.asarray(z, np.int64), fp.mu, fp.km_shift), axis=1)
        tie = bool(k > 1 and np.any(d[:, 0] == d[:, 1]))
    empty = stats is not None and bool(np.any(stats.eta < pr.r_one))
    _sample_pass({"k": "1" if k == 1 else "k_max" if k == k_max else "between", "n": _n_bin(n),
                  "preset": pr.name, "alg": "km" if alg else "em", "km_tie": tie, "empty": empty,
                  "far": (not alg) and dropped > 0})
    _export()


def sample_status(status: int) -> None:
    if not ENABLED:
        return
    from pymodel.core import regmap

    bits = [b for b in STATUS_BITS if status & regmap.bit("STATUS", b)]
    if bits:
        _sample_status(bits)
        _export()


def sample_stall(channels: list[str]) -> None:
    if not ENABLED:
        return
    _sample_stall(channels)
    _export()
