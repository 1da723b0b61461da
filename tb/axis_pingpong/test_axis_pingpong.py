"""axis_pingpong (two-word register FIFO): order and content under idle x backpressure, throughput (1-cycle
latency), the two words it holds when stalled, reset mid-stream. The checks are tb/common.py's,
shared with axis_fifo."""

from __future__ import annotations

from pathlib import Path

import cocotb
import pytest
from common import STALLS, TB, check_holds, check_order, check_reset_mid_stream, check_throughput, run_module

HERE = Path(__file__).resolve().parent


@cocotb.test()
@cocotb.parametrize(**STALLS)
async def run_test_data(dut, idle, backpressure):
    await check_order(TB(dut), idle, backpressure, frames=30)


@cocotb.test()
async def run_test_throughput(dut):
    """No stalls: N words leave in N + 1 cycles (1 = the documented latency)."""
    await check_throughput(TB(dut), latency=1)


@cocotb.test()
async def run_test_stall_holds_two_words(dut):
    """With the sink stopped the buffer holds two words and drops none."""
    await check_holds(TB(dut), capacity=2)


@cocotb.test()
async def run_test_reset_mid_stream(dut):
    await check_reset_mid_stream(TB(dut), fill=2)


CASES = [dict(DATA_WIDTH=8), dict(DATA_WIDTH=96)]


@pytest.mark.parametrize("parameters", CASES, ids=lambda p: f"w{p['DATA_WIDTH']}")
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_axis_pingpong(sim, parameters):
    run_module(sim, "axis_pingpong", HERE, parameters=parameters)
