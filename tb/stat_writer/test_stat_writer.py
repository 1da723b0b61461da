"""stat_writer: 64-bit word streams written through a cocotbext-axi AxiSlaveWrite into a guarded byte
array, compared byte for byte; bursts checked (INCR, contiguous, <= MAX_BURST_LEN, never across
4 KiB, AW in step with W); source idle x memory backpressure (AW, W) and B gaps; a SLVERR response
flagged while the rest of the block is still written and nothing outside it; one word per clock."""

from __future__ import annotations

from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.triggers import RisingEdge
from cocotbext.axi import AxiSlaveWrite, AxiStreamFrame, AxiWriteBus
from common import STALLS, run_module
from common import TB as BaseTB
from kmem_ps import GUARD, Ddr

HERE = Path(__file__).resolve().parent


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, sinks=(), start_high=False)
        self.bytes = self.width // 8
        self.max_burst = int(dut.MAX_BURST_LEN.value)
        self.ddr = Ddr(1 << 17)
        self.mem = AxiSlaveWrite(AxiWriteBus.from_prefix(dut, "m_axi"), dut.clk, dut.rst, target=self.ddr)
        self.bursts: list[tuple[int, int]] = []
        self.mon = None

    def set_idle_generator(self, gen=None):
        """Gaps on the word stream in and on the memory's write responses."""
        super().set_idle_generator(gen)
        if gen:
            self.mem.b_channel.set_pause_generator(gen())

    def set_backpressure_generator(self, gen=None):
        """The memory holds AW and W ready low (the writer has no stream out)."""
        if gen:
            self.mem.aw_channel.set_pause_generator(gen())
            self.mem.w_channel.set_pause_generator(gen())

    async def monitor(self):
        d = self.dut
        while True:
            await RisingEdge(d.clk)
            if int(d.m_axi_awvalid.value) and int(d.m_axi_awready.value):
                self.bursts.append((int(d.m_axi_awaddr.value), int(d.m_axi_awlen.value) + 1))
                assert int(d.m_axi_awburst.value) == 1 and 1 << int(d.m_axi_awsize.value) == self.bytes

    async def reset(self):
        await super().reset(start=0, addr=0, beats=0)
        if self.mon is None:
            self.mon = cocotb.start_soon(self.monitor())

    async def write_block(self, addr, beats):
        d = self.dut
        words = self.rng.integers(0, 1 << 63, beats * self.bytes // 8, dtype=np.int64).astype("<u8")
        data = words.tobytes()
        before = bytearray(self.ddr.mem)
        d.addr.value = addr
        d.beats.value = beats
        d.start.value = 1
        await RisingEdge(d.clk)
        d.start.value = 0
        await self.source.send(AxiStreamFrame(tdata=data))
        for _ in range(100 * (beats + 20)):
            await RisingEdge(d.clk)
            if not int(d.busy.value):
                break
        assert not int(d.busy.value), "writer still busy"
        assert self.ddr.dump(addr, len(data)) == data, f"block 0x{addr:x} x {beats}: data differ"
        after = bytearray(self.ddr.mem)
        after[addr:addr + len(data)] = before[addr:addr + len(data)]
        assert after == before, "a byte outside the block changed"
        pos = addr
        for a, n in self.bursts:
            assert a == pos and 1 <= n <= self.max_burst
            assert a // 4096 == (a + n * self.bytes - 1) // 4096, f"burst 0x{a:x}+{n} crosses 4 KiB"
            pos += n * self.bytes
        assert pos == addr + len(data)
        self.bursts.clear()
        return data


@cocotb.test()
@cocotb.parametrize(**STALLS)
async def run_test_blocks(dut, idle, backpressure):
    tb = TB(dut)
    tb.set_idle_generator(idle)
    tb.set_backpressure_generator(backpressure)
    await tb.reset()
    b = tb.bytes
    cases = [(0x1000, 1), (0x2000 - b, 3), (0x3000 - 2 * b, tb.max_burst + 3), (0x5000, 129 * 64 // b)]
    for _ in range(3):
        cases.append((int(tb.rng.integers(0x1000 // b, 0x18000 // b)) * b, int(tb.rng.integers(1, 300))))
    for addr, beats in cases:
        await tb.write_block(addr, beats)
        assert not int(dut.err.value)
    assert tb.ddr.mem[:0x1000] == bytes([GUARD]) * 0x1000


@cocotb.test()
async def run_test_write_error(dut):
    tb = TB(dut)
    await tb.reset()
    addr, beats = 0x4000, 200
    tb.ddr.fail = [(addr + 40 * tb.bytes, addr + 41 * tb.bytes, "w")]
    d = dut
    d.addr.value = addr
    d.beats.value = beats
    d.start.value = 1
    await RisingEdge(d.clk)
    d.start.value = 0
    await tb.source.send(AxiStreamFrame(tdata=bytes(beats * tb.bytes)))
    for _ in range(5000):
        await RisingEdge(d.clk)
        if not int(d.busy.value):
            break
    assert not int(d.busy.value) and int(d.err.value)
    assert all(addr <= a and a + n <= addr + beats * tb.bytes for a, n in tb.ddr.writes)
    tb.ddr.fail = []
    tb.bursts.clear()
    await tb.write_block(0x8000, 10)
    assert not int(dut.err.value)  # cleared by start


@cocotb.test()
async def run_test_throughput(dut):
    """No stalls: the writer takes one word per clock for the whole block."""
    tb = TB(dut)
    await tb.reset()
    d = dut
    beats = 8 * tb.max_burst
    words = beats * tb.bytes // 8
    d.addr.value = 0x1000
    d.beats.value = beats
    d.start.value = 1
    await RisingEdge(d.clk)
    d.start.value = 0
    tb.source.send_nowait(AxiStreamFrame(tdata=bytes(words * 8)))
    first = last = None
    edges = seen = 0
    while seen < words:
        await RisingEdge(d.clk)
        edges += 1
        if int(d.s_axis_tvalid.value) and int(d.s_axis_tready.value):
            seen += 1
            first = edges if first is None else first
            last = edges
    assert last - first == words - 1, f"{words} words took {last - first + 1} cycles"


@pytest.mark.parametrize("width,max_burst", [(128, 16), (64, 64), (512, 8)], ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_stat_writer(sim, width, max_burst):
    run_module(sim, "stat_writer", HERE,
               parameters={"DATA_WIDTH": width, "MAX_BURST_LEN": max_burst, "ADDR_WIDTH": 32, "LEN_WIDTH": 12})
