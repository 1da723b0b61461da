"""Shared cocotb helpers for the AXI-stream testbenches (imported by tb/<module>/test_*.py)."""

from __future__ import annotations

import itertools

from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiStreamBus, AxiStreamSink, AxiStreamSource


class TB:
    """Clock, reset and cocotbext-axi stream models on a DUT with s_axis_* in and m_axis_* out."""

    def __init__(self, dut):
        self.dut = dut
        self.width = int(dut.DATA_WIDTH.value)
        Clock(dut.clk, 4, unit="ns").start()
        self.source = AxiStreamSource(AxiStreamBus.from_prefix(dut, "s_axis"), dut.clk, dut.rst)
        self.sink = AxiStreamSink(AxiStreamBus.from_prefix(dut, "m_axis"), dut.clk, dut.rst)

    def set_idle_generator(self, gen=None):
        if gen:
            self.source.set_pause_generator(gen())

    def set_backpressure_generator(self, gen=None):
        if gen:
            self.sink.set_pause_generator(gen())

    async def reset(self):
        self.dut.rst.value = 1
        await ClockCycles(self.dut.clk, 3)
        self.dut.rst.value = 0
        await RisingEdge(self.dut.clk)


def pause():
    """A fixed, irregular pause pattern (1 = pause) for idle and backpressure generators."""
    return itertools.cycle([1, 1, 0, 1, 0, 0, 0, 1])


def random_frames(tb, count, rnd):
    """count frames of 1..12 words of random bytes, from the random.Random ``rnd``."""
    nbytes = tb.width // 8
    return [bytes(rnd.getrandbits(8) for _ in range(nbytes * rnd.randint(1, 12))) for _ in range(count)]


def transferred(dut, prefix: str) -> int:
    """1 if the stream ``prefix`` (e.g. "s_axis") completes a transfer on the edge just awaited."""
    return int(getattr(dut, f"{prefix}_tvalid").value) & int(getattr(dut, f"{prefix}_tready").value)


async def first_transfer(dut, prefix: str) -> None:
    """Wait for the edge of the first transfer on ``prefix``."""
    while not transferred(dut, prefix):
        await RisingEdge(dut.clk)


async def edges_until(dut, prefix: str, n: int) -> tuple[int, int]:
    """From the current edge, count edges until ``n`` transfers have happened on ``prefix``.

    Returns (edges to the first transfer, edges to the n-th), so a stream that moves one
    word per clock gives (f, f + n - 1).
    """
    first, edges, seen = None, 0, 0
    while seen < n:
        await RisingEdge(dut.clk)
        edges += 1
        if transferred(dut, prefix):
            seen += 1
            if first is None:
                first = edges
    return first, edges
