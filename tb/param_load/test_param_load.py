"""param_load: parameter-block beats (pymodel.layout.pack_params) to the core's parameter write
port, one component per clock, compared with the FixedParams written; partial last beats; idle."""

from __future__ import annotations

import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiStreamBus, AxiStreamFrame, AxiStreamSource
from common import pack, pause, random_params

from pymodel import layout, spec

HERE = Path(__file__).resolve().parent


class TB:
    def __init__(self, dut):
        self.dut = dut
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        self.k_max = int(dut.K_MAX.value)
        self.bytes = int(dut.DATA_WIDTH.value) // 8
        Clock(dut.clk, 4, unit="ns").start(start_high=False)
        self.source = AxiStreamSource(AxiStreamBus.from_prefix(dut, "s_axis"), dut.clk, dut.rst)
        self.rng = np.random.default_rng(cocotb.RANDOM_SEED)
        self.writes: list[tuple[int, int, int, int]] = []
        self.mon = None

    async def monitor(self):
        d = self.dut
        while True:
            await RisingEdge(d.clk)
            if int(d.param_wr_en.value):
                self.writes.append((int(d.param_wr_k.value), int(d.param_wr_mu.value), int(d.param_wr_rstd.value),
                                    int(d.param_wr_w.value)))

    async def reset(self):
        d = self.dut
        d.start.value = 0
        d.k.value = 0
        d.rst.value = 1
        await ClockCycles(d.clk, 3)
        d.rst.value = 0
        await RisingEdge(d.clk)
        if self.mon is None:
            self.mon = cocotb.start_soon(self.monitor())

    async def run(self, k):
        pr, d = self.pr, self.dut
        fp = random_params(pr, self.rng, k)
        data = layout.pack_params(pr, fp)
        data += bytes(self.rng.integers(0, 256, -len(data) % self.bytes, dtype=np.uint8))
        self.writes.clear()
        d.k.value = k
        d.start.value = 1
        await RisingEdge(d.clk)
        d.start.value = 0
        await self.source.send(AxiStreamFrame(tdata=data))
        await self.source.wait()
        while int(d.busy.value):
            await RisingEdge(d.clk)
        m = (1 << pr.bw_mu) - 1
        want = [(i, pack(fp.mu[i] & m, pr.bw_mu), pack(fp.rstd[i], pr.bw_rstd), int(fp.w[i])) for i in range(k)]
        assert self.writes == want, f"K={k}: parameter writes differ"


@cocotb.test()
@cocotb.parametrize(idle=[None, pause])
async def run_test_params(dut, idle):
    tb = TB(dut)
    if idle:
        tb.source.set_pause_generator(idle())
    await tb.reset()
    for k in sorted({1, 2, 3, tb.k_max - 1, tb.k_max} - {0}):
        await tb.run(k)


@cocotb.test()
async def run_test_full_rate(dut):
    """One write per clock: K writes on K consecutive edges."""
    tb = TB(dut)
    await tb.reset()
    await tb.run(tb.k_max)
    # the monitor saw them; consecutive edges show as a gap-free run (checked by timestamps below)
    tb.writes.clear()
    task = cocotb.start_soon(tb.run(tb.k_max))
    while not int(dut.param_wr_en.value):
        await RisingEdge(dut.clk)
    run = 0
    while int(dut.param_wr_en.value):
        run += 1
        await RisingEdge(dut.clk)
    assert run == tb.k_max, f"{tb.k_max} writes in {run}-cycle run"
    await task


@pytest.mark.parametrize("preset,k_max,width", [("exp5", 16, 128), ("exp2", 8, 128), ("exp5", 7, 256)],
                         ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_param_load(sim, preset, k_max, width, monkeypatch):
    from pymodel.simenv import RTL, run_cocotb

    monkeypatch.setenv("GAME_PRESET", preset)
    run_cocotb(sim=sim, toplevel="param_load", test_module="test_param_load", test_dir=HERE,
               parameters={**spec.rtl_parameters("param_load", preset, k_max), "DATA_WIDTH": width},
               sources=[RTL / "param_load.v"])
