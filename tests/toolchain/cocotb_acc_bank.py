"""cocotb side of the toolchain check: accumulate random words, compare every lane."""

import random

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import RisingEdge


@cocotb.test()
async def accumulates(dut):
    n, w = int(dut.N.value), int(dut.W.value)
    Clock(dut.clk, 4, unit="ns").start()
    dut.rst.value = 1
    dut.in_valid.value = 0
    dut.in_data.value = 0
    for _ in range(2):
        await RisingEdge(dut.clk)
    dut.rst.value = 0
    want = [0] * n
    for _ in range(200):
        v = random.getrandbits(16)
        valid = random.random() < 0.7
        dut.in_valid.value = int(valid)
        dut.in_data.value = v
        await RisingEdge(dut.clk)
        if valid:
            want = [(a + v * (i + 1)) % (1 << w) for i, a in enumerate(want)]
    dut.in_valid.value = 0
    await RisingEdge(dut.clk)
    got = int(dut.acc.value)
    for i in range(n):
        assert (got >> (i * w)) & ((1 << w) - 1) == want[i], f"lane {i}"
