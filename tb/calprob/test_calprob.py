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
from common import edges_until, first_transfer, pause, random_params, random_points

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
        self.dut.param_wr_en.value = 0
        await ClockCycles(self.dut.clk, 3)
        self.dut.rst.value = 0
        await RisingEdge(self.dut.clk)

    async def load(self, fp: fixed.FixedParams):
        pr, d = self.pr, self.dut
        mm, rm = (1 << pr.bw_mu) - 1, (1 << pr.bw_rstd) - 1
        for k in range(self.k_max):
            d.param_wr_en.value = 1
            d.param_wr_k.value = k
            d.param_wr_mu.value = sum((int(v) & mm) << (i * pr.bw_mu) for i, v in enumerate(fp.mu[k]))
            d.param_wr_rstd.value = sum((int(v) & rm) << (i * pr.bw_rstd) for i, v in enumerate(fp.rstd[k]))
            d.param_wr_w.value = int(fp.w[k])
            await RisingEdge(d.clk)
        d.param_wr_en.value = 0
        d.g_shift.value = fixed.g_shift(pr, fp)
        await RisingEdge(d.clk)

    async def run(self, z, fp, alg):
        pr = self.pr
        self.dut.alg.value = alg
        zm = (1 << pr.bw_z) - 1
        words = [sum((int(v) & zm) << (i * pr.bw_z) for i, v in enumerate(row)) for row in z]
        self.source.send_nowait(AxiStreamFrame(tdata=words))
        rx = await self.sink.recv()
        m = (1 << self.bw_v) - 1
        got = np.array([[(w >> (k * self.bw_v)) & m for k in range(self.k_max)] for w in rx.tdata], dtype=np.int64)
        want = fixed.calprob_em(pr, z, fp) if alg == 0 else fixed.calprob_km(pr, z, fp.mu)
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


def rtl_parameters(preset: str, k_max: int) -> dict:
    p = spec.preset(preset)
    return dict(K_MAX=k_max, BW_Z=p.bw_z, BW_MU=p.bw_mu, BW_RSTD=p.bw_rstd, BW_PI=p.bw_pi, BW_G=p.bw_g,
                BW_DIST=p.bw_dist, SH_MU=p.sh_mu, SH_U=p.sh_u, SH_LUT=p.sh_lut, SH_A=p.sh_A)


CASES = [("exp5", 4), ("exp2", 2), ("exp4", 3), ("exp3", 1)]


@pytest.mark.parametrize("preset,k_max", CASES, ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_calprob(sim, preset, k_max, monkeypatch):
    from pymodel.simenv import run_cocotb

    monkeypatch.setenv("GAME_PRESET", preset)
    run_cocotb(sim=sim, toplevel="calprob", test_module="test_calprob", test_dir=HERE,
               parameters=rtl_parameters(preset, k_max),
               seed=int(os.environ["GAME_SEED"]) if os.environ.get("GAME_SEED") else None)
