"""param_load: parameter-block beats (pymodel.core.layout.pack_params) to the core's parameter write
port, one component per clock, compared with the FixedParams written; partial last beats; idle."""

from __future__ import annotations

import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.triggers import RisingEdge
from cocotbext.axi import AxiStreamFrame
from common import TB as BaseTB
from common import pack, pause, random_params, run_module

from pymodel.core import layout, spec

HERE = Path(__file__).resolve().parent


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, sinks=(), start_high=False)
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        self.k_max = int(dut.K_MAX.value)
        self.bytes = self.width // 8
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
        await super().reset(start=0, k=0)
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
    tb.set_idle_generator(idle)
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
    run_module(sim, "param_load", HERE, preset=preset, k_max=k_max, monkeypatch=monkeypatch,
               parameters={"DATA_WIDTH": width})
