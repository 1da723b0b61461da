"""point_unpack (GetData's unpacking stage): point-buffer beats (pymodel.core.layout.pack_points) to one
point per clock, compared with the packed points; partial last beats; idle x backpressure; full rate."""

from __future__ import annotations

import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.triggers import RisingEdge
from cocotbext.axi import AxiStreamFrame
from common import STALLS, edges_until, first_transfer, pack_rows, run_module
from common import TB as BaseTB

from pymodel.core import layout, spec

HERE = Path(__file__).resolve().parent


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, byte_lanes={"m_axis": 1}, start_high=False)
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        self.bytes = self.width // 8

    async def reset(self):
        await super().reset(start=0, n=0)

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
@cocotb.parametrize(**STALLS)
async def run_test_points(dut, idle, backpressure):
    tb = TB(dut)
    tb.set_idle_generator(idle)
    tb.set_backpressure_generator(backpressure)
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
    run_module(sim, "point_unpack", HERE, preset=preset, monkeypatch=monkeypatch, parameters={"DATA_WIDTH": width})
