"""allocate_resp: r and the dropped flag equal pymodel.core.ip.allocate_em / allocate_km integer
for integer, in both modes, under idle x backpressure; s = 0 points, ties, inactive
components, K = 1; throughput and the stated latency."""

from __future__ import annotations

import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotbext.axi import AxiStreamFrame
from common import STALLS, edges_until, first_transfer, pack_rows, run_module, unpack_rows
from common import TB as BaseTB

from pymodel.core import ip, spec

HERE = Path(__file__).resolve().parent


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, byte_lanes=1)
        self.k_max = int(dut.K_MAX.value)
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        self.bw_v = self.pr.bw_v

    async def reset(self, alg=0, k_active=None):
        await super().reset(alg=alg, k_active=k_active or self.k_max)

    def pack(self, v):
        return pack_rows(v, self.bw_v)

    def unpack(self, words):
        return unpack_rows(words, self.pr.bw_r, self.k_max)

    async def run(self, v, alg, k_active):
        """Send values v (N, K_MAX): EM words {L, g}, K-means D; compare r and tuser with the model."""
        pr = self.pr
        self.dut.alg.value = alg
        self.dut.k_active.value = k_active
        self.source.send_nowait(AxiStreamFrame(tdata=self.pack(v)))
        rx = await self.sink.recv()
        got = self.unpack(rx.tdata)
        want = np.zeros_like(got)
        v = np.asarray(v, np.int64)[:, :k_active]
        if alg == 0:
            r, dropped = ip.allocate_em(pr, v & pr.g_max, far=v >> pr.bw_g)
        else:
            r, dropped = ip.allocate_km(pr, v), np.zeros(len(v), bool)
        want[:, :k_active] = r
        bad = np.argwhere(got != want)
        assert bad.size == 0, f"{len(bad)} mismatches, first (point, k, got, want): " + str(
            [(int(i), int(j), int(got[i, j]), int(want[i, j])) for i, j in bad[:5]])
        tuser = rx.tuser if isinstance(rx.tuser, list) else [rx.tuser] * len(rx.tdata)  # a scalar if all equal
        assert [int(u) for u in tuser] == [int(d) for d in dropped]


def em_values(pr, rng, n, k):
    """EM words {L, g}: g with saturated and all-zero (far) rows; far words with ties, dead
    components (L = 2^bw_l - 1) and rows where every component is dead."""
    g = rng.integers(0, pr.g_max + 1, size=(n, k)) >> rng.integers(0, pr.bw_g, size=(n, k))
    g[rng.random(n) < 0.3] = 0  # s = 0 points: they go by L
    g[0] = pr.g_max  # saturated
    far = rng.integers(0, 3 * 511 + 1, size=(n, k))  # L = i0 + i1 + i2, each index <= 511
    ties = rng.random(n) < 0.2
    far[ties] = far[ties, :1]  # every component equally far: index 0 must win
    far[rng.random((n, k)) < 0.2] = pr.l_dead  # w = 0
    far[1] = pr.l_dead  # a far point with no live component: r = 0
    g[1] = 0
    return (far << pr.bw_g) | g


def km_values(pr, rng, n, k):
    d = rng.integers(0, 1 << pr.bw_dist, size=(n, k)) >> rng.integers(0, pr.bw_dist, size=(n, k))
    ties = rng.random(n) < 0.3
    d[ties] = d[ties, :1]  # every component at the same distance: index 0 must win
    return d


@cocotb.test()
@cocotb.parametrize(**STALLS)
async def run_test_both_modes(dut, idle, backpressure):
    tb = TB(dut)
    await tb.start(idle, backpressure)
    rng = tb.rng
    k = tb.k_max
    await tb.run(em_values(tb.pr, rng, 120, k), 0, k)
    await tb.run(km_values(tb.pr, rng, 120, k), 1, k)
    if k > 1:
        await tb.run(em_values(tb.pr, rng, 60, k), 0, k - 1)  # the last component inactive
        await tb.run(km_values(tb.pr, rng, 60, k), 1, k - 1)
    await tb.run(em_values(tb.pr, rng, 20, k), 0, 1)  # K = 1
    assert tb.sink.empty()


@cocotb.test()
async def run_test_throughput_and_latency(dut):
    tb = TB(dut)
    await tb.reset()
    n, k = 60, tb.k_max
    latency = spec.allocate_resp_latency(k)  # rtl/allocate_resp.v header
    v = em_values(tb.pr, np.random.default_rng(2), n, k)
    task = cocotb.start_soon(tb.run(v, 0, k))
    await first_transfer(dut, "s_axis")
    first, last = await edges_until(dut, "m_axis", n)
    assert first == latency, f"latency {first}, documented {latency}"
    assert last == first + n - 1, f"{n} points took {last - first + 1} cycles to leave"
    await task



CASES = [("exp5", 4), ("exp5", 5), ("exp2", 3), ("exp3", 1)]


@pytest.mark.parametrize("preset,k_max", CASES, ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_allocate_resp(sim, preset, k_max, monkeypatch):
    run_module(sim, "allocate_resp", HERE, preset=preset, k_max=k_max, monkeypatch=monkeypatch)
