"""calprob: g (EM) and D (K-means) per component equal pymodel.fixed.calprob_em / calprob_km
integer for integer; idle x backpressure; parameter extremes (RStd 1 and max, w 0 and max,
means at the range limits), points at the range limits, throughput and latency."""

from __future__ import annotations

import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiStreamBus, AxiStreamFrame, AxiStreamSink, AxiStreamSource
from common import (
    drive_pass_settings,
    edges_until,
    first_transfer,
    pack_rows,
    pause,
    random_params,
    random_points,
    unpack_rows,
    write_params,
)

from pymodel import fixed, spec

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
LATENCY = 8  # rtl/calprob.v header


class TB:
    def __init__(self, dut):
        self.dut = dut
        self.k_max = int(dut.K_MAX.value)
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        self.bw_v = max(self.pr.bw_g, self.pr.bw_dist)
        Clock(dut.clk, 4, unit="ns").start()
        self.source = AxiStreamSource(AxiStreamBus.from_prefix(dut, "s_axis"), dut.clk, dut.rst, byte_lanes=1)
        self.sink = AxiStreamSink(AxiStreamBus.from_prefix(dut, "m_axis"), dut.clk, dut.rst, byte_lanes=1)

    async def reset(self):
        self.dut.rst.value = 1
        self.dut.alg.value = 0
        self.dut.g_shift.value = self.pr.sh_g
        self.dut.a_shift.value = 0
        self.dut.km_shift.value = 0
        self.dut.param_wr_en.value = 0
        await ClockCycles(self.dut.clk, 3)
        self.dut.rst.value = 0
        await RisingEdge(self.dut.clk)

    async def load(self, fp: fixed.FixedParams):
        """The pass settings (both modes' fields: this TB runs EM and K-means on one load), then the parameters."""
        pr, d = self.pr, self.dut
        drive_pass_settings(d, pr, fp, "em")
        await write_params(d, pr, fp)
        await RisingEdge(d.clk)

    async def run(self, z, fp, alg):
        pr = self.pr
        self.dut.alg.value = alg
        words = pack_rows(z, pr.bw_z)
        self.source.send_nowait(AxiStreamFrame(tdata=words))
        rx = await self.sink.recv()
        got = unpack_rows(rx.tdata, self.bw_v, self.k_max)
        want = fixed.calprob_em(pr, z, fp) if alg == 0 else fixed.calprob_km(pr, z, fp.mu, fp.km_shift)
        bad = np.argwhere(got != want)
        assert bad.size == 0, f"{len(bad)} mismatches (alg {alg}), first (point, k, got, want): " + str(
            [(int(i), int(j), int(got[i, j]), int(want[i, j])) for i, j in bad[:5]])


@cocotb.test()
@cocotb.parametrize(idle=[None, pause], backpressure=[None, pause])
async def run_test_both_modes(dut, idle, backpressure):
    tb = TB(dut)
    await tb.reset()
    if idle:
        tb.source.set_pause_generator(idle())
    if backpressure:
        tb.sink.set_pause_generator(backpressure())
    rng = np.random.default_rng(cocotb.RANDOM_SEED)
    dut._log.info("numpy seed %d", cocotb.RANDOM_SEED)
    fp = random_params(tb.pr, rng, tb.k_max)
    await tb.load(fp)
    z = random_points(tb.pr, rng, 160, fp)
    await tb.run(z, fp, 0)
    await tb.run(z, fp, 1)
    fp = random_params(tb.pr, rng, tb.k_max)  # reload between passes
    await tb.load(fp)
    await tb.run(random_points(tb.pr, rng, 60, fp), fp, 0)
    assert tb.sink.empty()


@cocotb.test()
async def run_test_throughput_and_latency(dut):
    tb = TB(dut)
    await tb.reset()
    rng = np.random.default_rng(3)
    fp = random_params(tb.pr, rng, tb.k_max)
    await tb.load(fp)
    n = 50
    task = cocotb.start_soon(tb.run(random_points(tb.pr, rng, n, fp), fp, 0))
    await first_transfer(dut, "s_axis")
    first, last = await edges_until(dut, "m_axis", n)
    assert first == LATENCY, f"latency {first}, documented {LATENCY}"
    assert last == first + n - 1
    await task



CASES = [("exp5", 4), ("exp2", 2), ("exp4", 3), ("exp3", 1)]


@pytest.mark.parametrize("preset,k_max", CASES, ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_calprob(sim, preset, k_max, monkeypatch):
    from pymodel.simenv import rtl_sources, run_cocotb

    monkeypatch.setenv("GAME_PRESET", preset)
    run_cocotb(sim=sim, toplevel="calprob", test_module="test_calprob", test_dir=HERE,
               parameters=spec.rtl_parameters("calprob", preset, k_max), sources=rtl_sources("calprob"))
