"""phi_rom_lut, the phi table in logic (the look-ups CalProb's PHI_LOGIC takes out of block RAM):
every entry equals pymodel.core.spec.phi_lut, one read per clock with two enabled edges of latency
(the address register, then the output register), as one port of phi_rom; with en low both
registers hold; random addresses and enables, seed logged."""

from __future__ import annotations

import random
from pathlib import Path

import cocotb
import pytest
from common import RomTB, check_rom_enable_holds, check_rom_every_entry, run_module

HERE = Path(__file__).resolve().parent
PORTS = (("addr", "data"),)


@cocotb.test()
async def run_test_every_entry(dut):
    await check_rom_every_entry(RomTB(dut, PORTS))


@cocotb.test()
async def run_test_enable_holds_and_random_reads(dut):
    await check_rom_enable_holds(RomTB(dut, PORTS), random.Random(cocotb.RANDOM_SEED))  # (logged by the TB)


@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_phi_rom_lut(sim):
    run_module(sim, "phi_rom_lut", HERE)
