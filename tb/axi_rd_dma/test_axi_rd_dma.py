"""axi_rd_dma (GetData's AXI4 read engine): transfers against a cocotbext-axi AxiSlaveRead over a
byte array, compared byte for byte; bursts checked (INCR, contiguous, <= MAX_BURST_LEN, never across
4 KiB); memory idle x AR backpressure x output backpressure; SLVERR beats flagged; cancel; the
read channel streaming one beat per clock with several bursts outstanding."""

from __future__ import annotations

import itertools
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.triggers import ClockCycles, RisingEdge, with_timeout
from cocotbext.axi import AxiReadBus, AxiSlaveRead
from common import TB as BaseTB
from common import pause, run_module
from kmem_ps import Ddr

HERE = Path(__file__).resolve().parent


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, sources=(), start_high=False)
        self.bytes = self.width // 8
        self.max_burst = int(dut.MAX_BURST_LEN.value)
        self.ddr = Ddr(1 << 18)
        self.ddr.mem[:] = self.rng.integers(0, 256, len(self.ddr.mem), dtype=np.uint8).tobytes()
        self.mem = AxiSlaveRead(AxiReadBus.from_prefix(dut, "m_axi"), dut.clk, dut.rst, target=self.ddr)
        self.bursts: list[tuple[int, int]] = []
        self.outstanding = 0
        self.max_outstanding = 0
        self.mon = None

    async def monitor(self):
        d = self.dut
        while True:
            await RisingEdge(d.clk)
            if int(d.m_axi_arvalid.value) and int(d.m_axi_arready.value):
                self.bursts.append((int(d.m_axi_araddr.value), int(d.m_axi_arlen.value) + 1))
                assert int(d.m_axi_arburst.value) == 1 and 1 << int(d.m_axi_arsize.value) == self.bytes
                self.outstanding += 1
                self.max_outstanding = max(self.max_outstanding, self.outstanding)
            if int(d.m_axi_rvalid.value) and int(d.m_axi_rready.value) and int(d.m_axi_rlast.value):
                self.outstanding -= 1

    async def reset(self):
        await super().reset(start=0, cancel=0, addr=0, beats=0)
        if self.mon is None:
            self.mon = cocotb.start_soon(self.monitor())

    def beat_user(self, frame, beats):
        """tuser per beat (cocotbext-axi keeps it per byte lane, or one value for the frame)."""
        u = frame.tuser
        return [int(u[i * self.bytes]) for i in range(beats)] if isinstance(u, list) else [int(u)] * beats

    async def start(self, addr, beats):
        d = self.dut
        d.addr.value = addr
        d.beats.value = beats
        d.start.value = 1
        await RisingEdge(d.clk)
        d.start.value = 0

    def check_bursts(self, addr, beats):
        pos = addr
        for a, n in self.bursts:
            assert a == pos, f"burst at 0x{a:x}, expected 0x{pos:x}"
            assert 1 <= n <= self.max_burst
            assert a // 4096 == (a + n * self.bytes - 1) // 4096, f"burst 0x{a:x}+{n} crosses 4 KiB"
            pos += n * self.bytes
        assert pos == addr + beats * self.bytes
        self.bursts.clear()

    async def transfer(self, addr, beats):
        await self.start(addr, beats)
        frame = await with_timeout(self.sink.recv(), 100 * (beats + 50), "ns")
        want = self.ddr.dump(addr, beats * self.bytes)
        assert bytes(frame.tdata) == want, f"transfer 0x{addr:x} x {beats}: data differ"
        while int(self.dut.busy.value):
            await RisingEdge(self.dut.clk)
        self.check_bursts(addr, beats)
        return frame


@cocotb.test()
@cocotb.parametrize(mem_idle=[None, pause], backpressure=[None, pause])
async def run_test_transfers(dut, mem_idle, backpressure):
    tb = TB(dut)
    if mem_idle:
        tb.mem.r_channel.set_pause_generator(mem_idle())
        tb.mem.ar_channel.set_pause_generator(mem_idle())
    tb.set_backpressure_generator(backpressure)
    await tb.reset()
    b = tb.bytes
    cases = [(0, 1), (4096 - b, 2), (4096 - 3 * b, tb.max_burst + 5), (0x2000, 4096 // b), (0x3000 + b, 700)]
    for _ in range(4):
        cases.append((int(tb.rng.integers(0, 0x20000 // b)) * b, int(tb.rng.integers(1, 600))))
    for addr, beats in cases:
        frame = await tb.transfer(addr, beats)
        assert not any(tb.beat_user(frame, beats))
        assert not int(dut.err.value)


@cocotb.test()
async def run_test_error_beats(dut):
    tb = TB(dut)
    await tb.reset()
    b = tb.bytes
    addr, beats = 0x4000, 300
    tb.ddr.fail = [(addr + 100 * b, addr + 101 * b, "r")]
    await tb.start(addr, beats)
    frame = await with_timeout(tb.sink.recv(), 100000, "ns")
    assert [i for i, u in enumerate(tb.beat_user(frame, beats)) if u] == [100]
    assert int(dut.err.value)
    tb.ddr.fail = []
    tb.bursts.clear()
    await tb.transfer(addr, beats)
    assert not int(dut.err.value)  # cleared by start


@cocotb.test()
async def run_test_cancel(dut):
    """Cancel with beats in the FIFO (output held off) and bursts in flight: nothing comes out, the
    engine goes idle, the next transfer is exact."""
    tb = TB(dut)
    tb.mem.r_channel.set_pause_generator(pause())
    tb.sink.set_pause_generator(itertools.repeat(1))
    await tb.reset()
    await tb.start(0x8000, 2000)
    await ClockCycles(dut.clk, 150)
    dut.cancel.value = 1
    await RisingEdge(dut.clk)
    dut.cancel.value = 0
    for _ in range(2000):
        await RisingEdge(dut.clk)
        if not int(dut.busy.value):
            break
    assert not int(dut.busy.value), "cancel did not end the transfer"
    assert tb.outstanding == 0
    assert not int(dut.m_axis_tvalid.value)
    tb.sink.set_pause_generator(itertools.repeat(0))
    await ClockCycles(dut.clk, 4)
    assert tb.sink.empty() and not tb.sink.active
    tb.bursts.clear()
    await tb.transfer(0x1000, 333)


@cocotb.test()
async def run_test_throughput(dut):
    """No stalls: after the first beat, one beat per clock; several bursts in flight."""
    tb = TB(dut)
    await tb.reset()
    beats = 8 * tb.max_burst
    await tb.start(0, beats)
    first = last = None
    edges, seen = 0, 0
    while seen < beats:
        await RisingEdge(dut.clk)
        edges += 1
        if int(dut.m_axis_tvalid.value) and int(dut.m_axis_tready.value):
            seen += 1
            first = edges if first is None else first
            last = edges
    dut._log.info("%d beats: first at %d, last at %d; %d bursts outstanding at most", beats, first, last,
                  tb.max_outstanding)
    assert last - first == beats - 1, f"{beats} beats took {last - first + 1} cycles"
    assert tb.max_outstanding >= 2
    await tb.sink.recv()


@pytest.mark.parametrize("width,max_burst,depth", [(128, 16, 64), (256, 64, 128)], ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_axi_rd_dma(sim, width, max_burst, depth):
    run_module(sim, "axi_rd_dma", HERE, parameters={"DATA_WIDTH": width, "MAX_BURST_LEN": max_burst,
                                                   "FIFO_DEPTH": depth, "ADDR_WIDTH": 32, "LEN_WIDTH": 16})
