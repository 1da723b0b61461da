"""collect_stat: the statistics block equals pymodel.fixed.collect (+ trailer) integer for
integer, EM-like and K-means-like passes back to back, idle x backpressure on all three
streams, inactive components, N = 1, range limits, throughput and readout latency."""

from __future__ import annotations

import itertools
import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiStreamBus, AxiStreamFrame, AxiStreamSink, AxiStreamSource
from common import edges_until, first_transfer, pack_rows

from pymodel import fixed, layout, spec

HERE = Path(__file__).resolve().parent
MASK64 = (1 << 64) - 1


class TB:
    def __init__(self, dut):
        self.dut = dut
        self.k_max = int(dut.K_MAX.value)
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        Clock(dut.clk, 4, unit="ns").start()
        self.r_src = AxiStreamSource(AxiStreamBus.from_prefix(dut, "s_r_axis"), dut.clk, dut.rst, byte_lanes=1)
        self.z_src = AxiStreamSource(AxiStreamBus.from_prefix(dut, "s_z_axis"), dut.clk, dut.rst, byte_lanes=1)
        self.sink = AxiStreamSink(AxiStreamBus.from_prefix(dut, "m_axis"), dut.clk, dut.rst, byte_lanes=1)

    async def reset(self):
        self.dut.rst.value = 1
        self.dut.k_active.value = self.k_max
        await ClockCycles(self.dut.clk, 3)
        self.dut.rst.value = 0
        await RisingEdge(self.dut.clk)

    def set_generators(self, idle, backpressure):
        if idle:
            self.r_src.set_pause_generator(idle())
            self.z_src.set_pause_generator(itertools.islice(idle(), 3, None))
        if backpressure:
            self.sink.set_pause_generator(backpressure())

    async def run_pass(self, z, r, dropped, k_active):
        """Send one pass, return the statistics words, check them against the model."""
        pr = self.pr
        self.dut.k_active.value = k_active
        r_words = pack_rows(r, pr.bw_r)
        z_words = pack_rows(z, pr.bw_z)
        self.r_src.send_nowait(AxiStreamFrame(tdata=r_words, tuser=[int(d) for d in dropped]))
        self.z_src.send_nowait(AxiStreamFrame(tdata=z_words))
        rx = await self.sink.recv()
        eta, rho, tau = fixed.collect(pr, np.asarray(z, np.int64), np.asarray(r, np.int64)[:, :k_active])
        st = fixed.Stats(eta=eta, rho=rho, tau=tau, dropped=int(np.sum(dropped)), points=len(z))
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
@cocotb.parametrize(idle=[None, pause], backpressure=[None, pause])
async def run_test_passes(dut, idle, backpressure):
    tb = TB(dut)
    await tb.reset()
    tb.set_generators(idle, backpressure)
    rng = np.random.default_rng(cocotb.RANDOM_SEED)
    dut._log.info("numpy seed %d", cocotb.RANDOM_SEED)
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
    await RisingEdge(dut.clk)
    assert int(dut.m_axis_tvalid.value) == 0
    await RisingEdge(dut.clk)
    assert int(dut.m_axis_tvalid.value) == 1, "first statistics word not presented 2 edges after the last point"
    await task


# ------------------------------------------------------------------ pytest entry

CASES = [("exp5", 4), ("exp2", 3), ("exp5", 1)]


@pytest.mark.parametrize("preset,k_max", CASES, ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_collect_stat(sim, preset, k_max, monkeypatch):
    from pymodel.simenv import rtl_sources, run_cocotb

    monkeypatch.setenv("GAME_PRESET", preset)
    run_cocotb(sim=sim, toplevel="collect_stat", test_module="test_collect_stat", test_dir=HERE,
               parameters=spec.rtl_parameters("collect_stat", preset, k_max),
               sources=rtl_sources("collect_stat"))
