"""axis_fifo: order and content under idle x backpressure, capacity, throughput, reset."""

from __future__ import annotations

import random
from pathlib import Path

import cocotb
import pytest
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiStreamFrame
from common import TB, edges_until, first_transfer, pause, random_frames, transferred

HERE = Path(__file__).resolve().parent


@cocotb.test()
@cocotb.parametrize(idle=[None, pause], backpressure=[None, pause])
async def run_test_data(dut, idle, backpressure):
    tb = TB(dut)
    await tb.reset()
    tb.set_idle_generator(idle)
    tb.set_backpressure_generator(backpressure)
    rnd = random.Random(cocotb.RANDOM_SEED)
    frames = random_frames(tb, 20, rnd)
    for f in frames:
        await tb.source.send(AxiStreamFrame(f))
    for f in frames:
        rx = await tb.sink.recv()
        assert bytes(rx.tdata) == f
    assert tb.sink.empty()


@cocotb.test()
async def run_test_capacity(dut):
    """With the sink stopped the FIFO takes exactly DEPTH + 1 words, then deasserts tready."""
    tb = TB(dut)
    depth = int(dut.DEPTH.value)
    await tb.reset()
    tb.sink.pause = True
    nbytes = tb.width // 8
    words = [bytes([i & 0xFF]) * nbytes for i in range(depth + 4)]
    accepted = 0
    for w in words:
        tb.source.send_nowait(AxiStreamFrame(w))
    for _ in range(depth + 20):
        await RisingEdge(dut.clk)
        accepted += transferred(dut, "s_axis")
    assert int(dut.s_axis_tready.value) == 0
    assert accepted == depth + 1, f"accepted {accepted} words with the sink stopped"
    tb.sink.pause = False
    for w in words:
        rx = await tb.sink.recv()
        assert bytes(rx.tdata) == w
    assert tb.sink.empty()


@cocotb.test()
async def run_test_throughput(dut):
    """No stalls: N single-word frames leave in N + 2 cycles (2 = the documented latency)."""
    tb = TB(dut)
    await tb.reset()
    n = 64
    nbytes = tb.width // 8
    words = [bytes([i & 0xFF]) * nbytes for i in range(n)]
    for w in words:
        tb.source.send_nowait(AxiStreamFrame(w))
    await first_transfer(dut, "s_axis")
    _, cycles = await edges_until(dut, "m_axis", n)
    assert cycles <= n + 2, f"{n} words took {cycles} cycles"
    for w in words:
        assert bytes((await tb.sink.recv()).tdata) == w


@cocotb.test()
async def run_test_reset_mid_stream(dut):
    """Reset empties the FIFO; the next stream passes unharmed."""
    tb = TB(dut)
    await tb.reset()
    tb.sink.pause = True
    nbytes = tb.width // 8
    for i in range(5):
        await tb.source.send(AxiStreamFrame(bytes([i]) * nbytes))
    await ClockCycles(dut.clk, 10)
    await tb.source.wait()
    await tb.reset()
    tb.sink.clear()
    assert int(dut.m_axis_tvalid.value) == 0
    tb.sink.pause = False
    frames = [bytes([0xA0 + i]) * nbytes for i in range(4)]
    for f in frames:
        await tb.source.send(AxiStreamFrame(f))
    for f in frames:
        assert bytes((await tb.sink.recv()).tdata) == f
    await ClockCycles(dut.clk, 5)
    assert tb.sink.empty()


# ------------------------------------------------------------------ pytest entry
CASES = [dict(DATA_WIDTH=8, DEPTH=4), dict(DATA_WIDTH=64, DEPTH=32)]


@pytest.mark.parametrize("parameters", CASES, ids=lambda p: f"w{p['DATA_WIDTH']}d{p['DEPTH']}")
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_axis_fifo(sim, parameters):
    from pymodel.simenv import run_cocotb

    run_cocotb(sim=sim, toplevel="axis_fifo", test_module="test_axis_fifo", test_dir=HERE, parameters=parameters)
