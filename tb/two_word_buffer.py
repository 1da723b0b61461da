"""The cocotb tests of the two-word stream buffers, axis_register (skid buffer) and axis_pingpong
(two-word register FIFO), whose handshakes are the same cycle for cycle (formal/axis_pingpong.sby's
task bmc_equiv): order and content under idle x backpressure, throughput (1-cycle latency), the two
words a buffer holds when its sink stops, reset mid-stream. The checks are tb/common.py's, shared
with axis_fifo. tb/axis_register/ and tb/axis_pingpong/ import these tests (cocotb finds a test
among a test module's names) and build their own toplevel."""

from __future__ import annotations

import cocotb
from common import STALLS, TB, check_holds, check_order, check_reset_mid_stream, check_throughput

# the parameter sets both testbenches build: the narrowest word and one wider than kmem_top's beats
CASES = [dict(DATA_WIDTH=8), dict(DATA_WIDTH=96)]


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
    """With the sink stopped the buffer holds two words (output + skid, or both halves) and drops none."""
    await check_holds(TB(dut), capacity=2)


@cocotb.test()
async def run_test_reset_mid_stream(dut):
    await check_reset_mid_stream(TB(dut), fill=2)
