"""point_unpack (GetData's unpacking stage): point-buffer beats (pymodel.layout.pack_points) to one
point per clock, compared with the packed points; partial last beats; idle x backpressure; full rate."""

from __future__ import annotations

import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiStreamBus, AxiStreamFrame, AxiStreamSink, AxiStreamSource
from common import edges_until, first_transfer, pack_rows, pause

from pymodel import layout, spec

HERE = Path(__file__).resolve().parent


class TB:
    def __init__(self, dut):
        self.dut = dut
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        self.bytes = int(dut.DATA_WIDTH.value) // 8
        Clock(dut.clk, 4, unit="ns").start(start_high=False)
        self.source = AxiStreamSource(AxiStreamBus.from_prefix(dut, "s_axis"), dut.clk, dut.rst)
        self.sink = AxiStreamSink(AxiStreamBus.from_prefix(dut, "m_axis"), dut.clk, dut.rst, byte_lanes=1)
        self.rng = np.random.default_rng(cocotb.RANDOM_SEED)

    async def reset(self):
        d = self.dut
        d.start.value = 0
        d.n.value = 0
        d.rst.value = 1
        await ClockCycles(d.clk, 3)
        d.rst.value = 0
        await RisingEdge(d.clk)

    async def run(self, n):
        pr, d = self.pr, self.dut
        lo, hi = -(1 << (pr.bw_z - 1)), (1 << (pr.bw_z - 1)) - 1
        z = self.rng.integers(lo, hi + 1, (n, 3))
        z[0] = [lo, hi, -1]
        data = layout.pack_points(pr, z)
        pad = -len(data) % self.bytes  # the buffer ends mid-beat: the rest of the beat is garbage
        data += bytes(self.rng.integers(0, 256, pad, dtype=np.uint8))
        d.n.value = n
        d.start.value = 1
        await RisingEdge(d.clk)
        d.start.value = 0
        self.source.send_nowait(AxiStreamFrame(tdata=data))
        rx = await self.sink.recv()
        assert list(rx.tdata) == pack_rows(z, pr.bw_z), f"N={n}: points differ"
        assert self.sink.empty()


@cocotb.test()
@cocotb.parametrize(idle=[None, pause], backpressure=[None, pause])
async def run_test_points(dut, idle, backpressure):
    tb = TB(dut)
    if idle:
        tb.source.set_pause_generator(idle())
    if backpressure:
        tb.sink.set_pause_generator(backpressure())
    await tb.reset()
    for n in (1, 2, 3, 4, 5, 7, 8, 9, 100, 257):
        await tb.run(n)


@cocotb.test()
async def run_test_full_rate(dut):
    tb = TB(dut)
    await tb.reset()
    n = 400
    task = cocotb.start_soon(tb.run(n))
    await first_transfer(dut, "m_axis")
    _, edges = await edges_until(dut, "m_axis", n - 1)
    assert edges == n - 1, f"{n} points took {edges + 1} cycles"
    await task


@pytest.mark.parametrize("preset,width", [("exp5", 128), ("exp2", 128), ("exp5", 32)], ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_point_unpack(sim, preset, width, monkeypatch):
    from pymodel.simenv import RTL, run_cocotb

    monkeypatch.setenv("GAME_PRESET", preset)
    run_cocotb(sim=sim, toplevel="point_unpack", test_module="test_point_unpack", test_dir=HERE,
               parameters={**spec.rtl_parameters("point_unpack", preset, 1), "DATA_WIDTH": width},
               sources=[RTL / "point_unpack.v"])
