"""allocate_resp: r and the dropped flag equal pymodel.core.fixed.allocate_em / allocate_km integer
for integer, in both modes, under idle x backpressure; s = 0 points, ties, inactive
components, K = 1; throughput and the stated latency."""

from __future__ import annotations

import math
import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotbext.axi import AxiStreamFrame
from common import STALLS, edges_until, first_transfer, pack_rows, run_module, unpack_rows
from common import TB as BaseTB

from pymodel.core import fixed, spec

HERE = Path(__file__).resolve().parent


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, byte_lanes=1)
        self.k_max = int(dut.K_MAX.value)
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        self.bw_v = max(self.pr.bw_g, self.pr.bw_dist)

    async def reset(self, alg=0, k_active=None):
        await super().reset(alg=alg, k_active=k_active or self.k_max)

    def pack(self, v):
        return pack_rows(v, self.bw_v)

    def unpack(self, words):
        return unpack_rows(words, self.pr.bw_r, self.k_max)

    async def run(self, v, alg, k_active):
        """Send values v (N, K_MAX), compare r and dropped with the model."""
        pr = self.pr
        self.dut.alg.value = alg
        self.dut.k_active.value = k_active
        self.source.send_nowait(AxiStreamFrame(tdata=self.pack(v)))
        rx = await self.sink.recv()
        got = self.unpack(rx.tdata)
        want = np.zeros_like(got)
        if alg == 0:
            r, dropped = fixed.allocate_em(pr, np.asarray(v, np.int64)[:, :k_active])
        else:
            r, dropped = fixed.allocate_km(pr, np.asarray(v, np.int64)[:, :k_active]), np.zeros(len(v), bool)
        want[:, :k_active] = r
        bad = np.argwhere(got != want)
        assert bad.size == 0, f"{len(bad)} mismatches, first (point, k, got, want): " + str(
            [(int(i), int(j), int(got[i, j]), int(want[i, j])) for i, j in bad[:5]])
        tuser = rx.tuser if isinstance(rx.tuser, list) else [rx.tuser] * len(rx.tdata)  # a scalar if all equal
        assert [int(u) for u in tuser] == [int(d) for d in dropped]


def em_values(pr, rng, n, k):
    g = rng.integers(0, pr.g_max + 1, size=(n, k)) >> rng.integers(0, pr.bw_g, size=(n, k))
    g[rng.random(n) < 0.1] = 0  # s = 0 points
    g[0] = pr.g_max  # saturated
    return g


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
    latency = math.ceil(math.log2(k)) + 18 if k > 1 else 18  # rtl/allocate_resp.v header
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
