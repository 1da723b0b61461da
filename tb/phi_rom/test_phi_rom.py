"""phi_rom: every entry of the table on both ports equals pymodel.core.spec.phi_lut, one read per clock
with two enabled edges of latency (the block RAM's read register, then its output register); with
en low both registers hold; random addresses and enables, seed logged. (tb/phi_rom_lut runs the same
checks on the table in logic, one port.)"""

from __future__ import annotations

import random
from pathlib import Path

import cocotb
import pytest
from common import RomTB, check_rom_enable_holds, check_rom_every_entry, run_module

HERE = Path(__file__).resolve().parent
PORTS = (("addr_a", "data_a"), ("addr_b", "data_b"))


@cocotb.test()
async def run_test_every_entry_both_ports(dut):
    await check_rom_every_entry(RomTB(dut, PORTS))


@cocotb.test()
async def run_test_enable_holds_and_random_reads(dut):
    await check_rom_enable_holds(RomTB(dut, PORTS), random.Random(cocotb.RANDOM_SEED))  # (logged by the TB)


@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_phi_rom(sim):
    run_module(sim, "phi_rom", HERE)
