"""phi_rom: every entry of the table on both ports equals pymodel.core.spec.phi_lut, one read per clock
with two enabled edges of latency (the block RAM's read register, then its output register); with
en low both registers hold; random addresses and enables, seed logged."""

from __future__ import annotations

import random
from pathlib import Path

import cocotb
import pytest
from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge
from common import TB as BaseTB
from common import run_module

from pymodel.core import spec

HERE = Path(__file__).resolve().parent


class TB(BaseTB):
    """The ROM has no reset and no streams: the base gives the clock and the seed."""

    def __init__(self, dut):
        super().__init__(dut, sources=(), sinks=())
        self.size = 1 << int(dut.ADDR_WIDTH.value)
        self.lut = [int(v) for v in spec.phi_lut()]
        dut.en.value = 0
        dut.addr_a.value = 0
        dut.addr_b.value = 0

    async def cycle(self, a: int, b: int, en: bool) -> tuple[int | None, int | None]:
        """Drive the ports between edges, return the outputs after the next rising edge."""
        await FallingEdge(self.dut.clk)
        self.dut.addr_a.value = a
        self.dut.addr_b.value = b
        self.dut.en.value = int(en)
        await RisingEdge(self.dut.clk)
        await ReadOnly()
        # None for an output register not yet loaded (X in the first cycles)
        return tuple(int(v) if v.is_resolvable else None for v in (self.dut.data_a.value, self.dut.data_b.value))


@cocotb.test()
async def run_test_every_entry_both_ports(dut):
    tb = TB(dut)
    assert tb.size == len(tb.lut)
    # port a counts up while port b counts down, one read per clock
    for i in range(tb.size + 1):
        got = await tb.cycle(i % tb.size, tb.size - 1 - i % tb.size, True)
        if i >= 1:  # the word addressed one edge earlier
            assert got == (tb.lut[i - 1], tb.lut[tb.size - i]), f"entry {i - 1}: {got}"
    assert tb.lut[-1] == 0  # the entry CalProb clamps larger indices to


@cocotb.test()
async def run_test_enable_holds_and_random_reads(dut):
    tb = TB(dut)
    rng = random.Random(cocotb.RANDOM_SEED)  # (logged by the TB)
    await tb.cycle(3, 200, True)
    read = (tb.lut[3], tb.lut[200])  # in the read register
    held = await tb.cycle(7, 9, True)
    assert held == read
    read = (tb.lut[7], tb.lut[9])
    for _ in range(20):  # en low: new addresses, old data in both registers
        assert await tb.cycle(rng.randrange(tb.size), rng.randrange(tb.size), False) == held
    for _ in range(500):
        a, b, en = rng.randrange(tb.size), rng.randrange(tb.size), rng.random() < 0.7
        got = await tb.cycle(a, b, en)
        if en:
            held, read = read, (tb.lut[a], tb.lut[b])
        assert got == held, f"a={a} b={b} en={en}: {got}"


@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_phi_rom(sim):
    run_module(sim, "phi_rom", HERE)
