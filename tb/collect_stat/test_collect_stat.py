"""collect_stat: the statistics block equals pymodel.core.ip.collect (+ trailer) integer for
integer, EM-like and K-means-like passes back to back, idle x backpressure on all three
streams, inactive components, N = 1, range limits, throughput and readout latency."""

from __future__ import annotations

import itertools
import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.triggers import RisingEdge
from cocotbext.axi import AxiStreamFrame
from common import STALLS, edges_until, first_transfer, pack_rows, run_module
from common import TB as BaseTB

from pymodel.core import ip, layout, spec

HERE = Path(__file__).resolve().parent
MASK64 = (1 << 64) - 1


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, sources=("s_r_axis", "s_z_axis"), byte_lanes=1)
        self.r_src, self.z_src = self.sources["s_r_axis"], self.sources["s_z_axis"]
        self.k_max = int(dut.K_MAX.value)
        self.pr = spec.preset(os.environ["GAME_PRESET"])

    async def reset(self):
        await super().reset(k_active=self.k_max)

    def set_idle_generator(self, gen=None):
        """Pauses on both inputs, out of step: the z stream's pattern runs 3 cycles ahead."""
        if gen:
            self.r_src.set_pause_generator(gen())
            self.z_src.set_pause_generator(itertools.islice(gen(), 3, None))

    async def run_pass(self, z, r, dropped, k_active):
        """Send one pass, return the statistics words, check them against the model."""
        pr = self.pr
        self.dut.k_active.value = k_active
        r_words = pack_rows(r, pr.bw_r)
        z_words = pack_rows(z, pr.bw_z)
        self.r_src.send_nowait(AxiStreamFrame(tdata=r_words, tuser=[int(d) for d in dropped]))
        self.z_src.send_nowait(AxiStreamFrame(tdata=z_words))
        rx = await self.sink.recv()
        eta, rho, tau = ip.collect(pr, np.asarray(z, np.int64), np.asarray(r, np.int64)[:, :k_active])
        st = ip.Stats(eta=eta, rho=rho, tau=tau, dropped=int(np.sum(dropped)), points=len(z))
        want = [int(v) & MASK64 for v in np.frombuffer(layout.pack_stats(st), dtype="<i8")]
        got = list(rx.tdata)
        assert len(got) == len(want), f"{len(got)} words, want {len(want)}"
        bad = [(i // 8, i % 8, hex(a), hex(b)) for i, (a, b) in enumerate(zip(got, want, strict=True)) if a != b]
        assert not bad, f"(record, word, got, want): {bad[:6]}"


def pause():
    return itertools.cycle([1, 1, 0, 1, 0, 0, 0, 1, 0])


def em_like(pr, rng, n, k):
    """Points over the whole range and random responsibilities; some points dropped (r = 0)."""
    z = rng.integers(-(1 << (pr.bw_z - 1)), 1 << (pr.bw_z - 1), size=(n, 3))
    r = rng.integers(0, pr.r_one + 1, size=(n, k)) >> rng.integers(0, pr.bw_r, size=(n, k))
    dropped = rng.random(n) < 0.1
    r[dropped] = 0
    return z, r, dropped


def km_like(pr, rng, n, k):
    z = rng.integers(-(1 << (pr.bw_z - 1)), 1 << (pr.bw_z - 1), size=(n, 3))
    r = np.zeros((n, k), np.int64)
    r[np.arange(n), rng.integers(0, k, n)] = pr.r_one
    return z, r, np.zeros(n, bool)


@cocotb.test()
@cocotb.parametrize(**STALLS)
async def run_test_passes(dut, idle, backpressure):
    tb = TB(dut)
    await tb.start(idle, backpressure)
    rng = tb.rng
    k = tb.k_max
    z, r, d = em_like(tb.pr, rng, 150, k)
    await tb.run_pass(z, r, d, max(1, k - 1))  # the last component inactive
    z, r, d = km_like(tb.pr, rng, 120, k)
    await tb.run_pass(z, r, d, k)  # starts from cleared accumulators
    assert tb.sink.empty()


@cocotb.test()
async def run_test_single_point_and_limits(dut):
    tb = TB(dut)
    await tb.reset()
    pr, k = tb.pr, tb.k_max
    lo, hi = -(1 << (pr.bw_z - 1)), (1 << (pr.bw_z - 1)) - 1
    await tb.run_pass(np.array([[lo, hi, lo]]), np.full((1, k), pr.r_one), np.array([False]), k)
    z = np.array([[lo, lo, lo], [hi, hi, hi], [lo, hi, 0]] * 20)
    await tb.run_pass(z, np.full((60, k), pr.r_one), np.zeros(60, bool), 1)  # K = 1


@cocotb.test()
async def run_test_throughput_and_latency(dut):
    tb = TB(dut)
    await tb.reset()
    pr, k, n = tb.pr, tb.k_max, 80
    rng = np.random.default_rng(1)
    z, r, d = em_like(pr, rng, n, k)
    task = cocotb.start_soon(tb.run_pass(z, r, d, k))
    await first_transfer(dut, "s_r_axis")
    _, cycles = await edges_until(dut, "s_r_axis", n - 1)
    assert cycles == n - 1, f"{n} points took {cycles + 1} cycles"
    start = spec.COLLECT_STAT_READOUT_START
    for edge in range(1, start + 1):
        await RisingEdge(dut.clk)
        want = int(edge == start)
        assert int(dut.m_axis_tvalid.value) == want, (
            f"edge {edge} after the last point: tvalid {int(dut.m_axis_tvalid.value)}, "
            f"first statistics word due at edge {start}"
        )
    await task


# ------------------------------------------------------------------ pytest entry

# K_MAX = 12: both readout stages select (2 bits each) and records 12 to 15 are padding. Exp5 packs
# r z_x and r z_y into one product (PACK_RZ = 1, the default); "exp5-4-pack_rz0" is the same with two
# products, as on an 18 x 18 multiplier (ECP5); Exp2's 16-bit operands do not fit the packing.
CASES = [("exp5", 4, {}), ("exp2", 3, {}), ("exp5", 1, {}), ("exp5", 12, {}), ("exp5", 4, {"PACK_RZ": 0})]


@pytest.mark.parametrize("preset,k_max,params", CASES,
                         ids=[f"{p}-{k}" + "".join(f"-{n.lower()}{v}" for n, v in q.items()) for p, k, q in CASES])
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_collect_stat(sim, preset, k_max, params, monkeypatch):
    run_module(sim, "collect_stat", HERE, preset=preset, k_max=k_max, monkeypatch=monkeypatch, parameters=params)
