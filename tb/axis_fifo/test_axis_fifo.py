"""axis_fifo: order and content under idle x backpressure, capacity (DEPTH + 1 words), throughput
(2-cycle latency), reset mid-stream. The checks are tb/common.py's, shared with axis_register."""

from __future__ import annotations

from pathlib import Path

import cocotb
import pytest
from common import STALLS, TB, check_holds, check_order, check_reset_mid_stream, check_throughput, run_module

HERE = Path(__file__).resolve().parent


@cocotb.test()
@cocotb.parametrize(**STALLS)
async def run_test_data(dut, idle, backpressure):
    await check_order(TB(dut), idle, backpressure, frames=20)


@cocotb.test()
async def run_test_capacity(dut):
    """With the sink stopped the FIFO takes exactly DEPTH + 1 words, then deasserts tready."""
    await check_holds(TB(dut), capacity=int(dut.DEPTH.value) + 1)


@cocotb.test()
async def run_test_throughput(dut):
    """No stalls: N single-word frames leave in N + 2 cycles (2 = the documented latency)."""
    await check_throughput(TB(dut), latency=2)


@cocotb.test()
async def run_test_reset_mid_stream(dut):
    """Reset empties the FIFO; the next stream passes unharmed."""
    await check_reset_mid_stream(TB(dut), fill=5)


# ------------------------------------------------------------------ pytest entry
CASES = [dict(DATA_WIDTH=8, DEPTH=4), dict(DATA_WIDTH=64, DEPTH=32)]


@pytest.mark.parametrize("parameters", CASES, ids=lambda p: f"w{p['DATA_WIDTH']}d{p['DEPTH']}")
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_axis_fifo(sim, parameters):
    run_module(sim, "axis_fifo", HERE, parameters=parameters)
