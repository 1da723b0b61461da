"""recip_unit: e, q and the zero flag equal pymodel.core.ip.reciprocal for every s, under
idle x backpressure; edge values; throughput and the stated latency; tuser passes through."""

from __future__ import annotations

import random
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.triggers import ClockCycles
from cocotbext.axi import AxiStreamFrame
from common import STALLS, edges_until, first_transfer, run_module
from common import TB as BaseTB

from pymodel.core import spec
from pymodel.core.ip import reciprocal

HERE = Path(__file__).resolve().parent
LATENCY = spec.RECIP_LATENCY  # rtl/recip_unit.v header


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, byte_lanes=1)
        self.s_width = int(dut.S_WIDTH.value)

    def expected(self, s):
        e, q, zero = reciprocal(np.array(s, dtype=np.int64))
        return [(int(z) << 21) | (int(ee) << 16) | int(qq) for z, ee, qq in zip(zero, e, q, strict=True)]

    def edge_values(self):
        top = (1 << self.s_width) - 1
        vals = [0, 1, 2, 3, top, top - 1, (1 << 15) - 1, 1 << 15, (1 << 15) + 1, (1 << 16) - 1, 1 << 16]
        vals += [1 << b for b in range(self.s_width)] + [(1 << b) - 1 for b in range(2, self.s_width + 1)]
        return [v for v in vals if 0 <= v <= top]


@cocotb.test()
@cocotb.parametrize(**STALLS)
async def run_test_values(dut, idle, backpressure):
    tb = TB(dut)
    await tb.start(idle, backpressure)
    rng = tb.rng
    s = tb.edge_values() + rng.integers(0, 1 << tb.s_width, 300).tolist()
    s += (rng.integers(1, 1 << 16, 100) >> rng.integers(0, 16, 100)).tolist()  # small s: left shifts
    user = [random.getrandbits(int(dut.USER_WIDTH.value)) for _ in s]
    await tb.source.send(AxiStreamFrame(tdata=s, tuser=user))
    rx = await tb.sink.recv()
    want = tb.expected(s)
    bad = [(v, hex(a), hex(b)) for v, a, b in zip(s, rx.tdata, want, strict=True) if a != b]
    assert not bad, f"{len(bad)} mismatches, first: s, got, want = {bad[:5]}"
    assert list(rx.tuser) == user
    assert tb.sink.empty()


@cocotb.test()
async def run_test_throughput_and_latency(dut):
    tb = TB(dut)
    await tb.reset()
    n = 100
    s = list(range(1, n + 1))
    tb.source.send_nowait(AxiStreamFrame(tdata=s, tuser=[0] * n))
    await first_transfer(dut, "s_axis")
    first_out, cycles = await edges_until(dut, "m_axis", n)
    assert first_out == LATENCY, f"latency {first_out}, documented {LATENCY}"
    assert cycles == n - 1 + LATENCY, f"{n} values took {cycles} cycles"
    assert list((await tb.sink.recv()).tdata) == tb.expected(s)


@cocotb.test()
async def run_test_reset_flushes(dut):
    tb = TB(dut)
    await tb.reset()
    tb.sink.pause = True
    tb.source.send_nowait(AxiStreamFrame(tdata=[5, 6, 7], tuser=[0, 0, 0]))
    await ClockCycles(dut.clk, 30)
    await tb.reset()
    tb.sink.clear()
    assert int(dut.m_axis_tvalid.value) == 0
    tb.sink.pause = False
    await tb.source.send(AxiStreamFrame(tdata=[1000, 0], tuser=[1, 0]))
    rx = await tb.sink.recv()
    assert list(rx.tdata) == tb.expected([1000, 0])
    await ClockCycles(dut.clk, 30)
    assert tb.sink.empty()


CASES = [dict(S_WIDTH=24, USER_WIDTH=8), dict(S_WIDTH=17, USER_WIDTH=1)]


@pytest.mark.parametrize("parameters", CASES, ids=lambda p: f"s{p['S_WIDTH']}u{p['USER_WIDTH']}")
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_recip_unit(sim, parameters):
    run_module(sim, "recip_unit", HERE, parameters=parameters)
