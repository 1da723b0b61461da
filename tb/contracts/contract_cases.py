"""Cocotb cases that break a module header's contract on purpose; the RTL's simulation-only
contract checks (`ifndef SYNTHESIS` blocks with $fatal) must stop the simulation, naming the rule.
Run by tests/test_contracts.py, one case per simulation ($CONTRACT_CASE)."""

from __future__ import annotations

import os

import cocotb
import numpy as np
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiStreamFrame
from common import TB, drive_pass_settings, pack_rows, random_params, random_points, write_params

from pymodel.core import spec


@cocotb.test()
async def run_contract_case(dut):
    case = os.environ["CONTRACT_CASE"]
    pr = spec.preset(os.environ["GAME_PRESET"])
    rng = np.random.default_rng(1)
    tb = TB(dut, byte_lanes=1)
    k = int(dut.K_MAX.value)
    fp = random_params(pr, rng, k)
    z = random_points(pr, rng, 64, fp)
    await tb.reset(alg=0, g_shift=pr.sh_g, a_shift=0, km_shift=0, param_wr_en=0,
                   **({"k_active": k} if hasattr(dut, "k_active") else {}))
    drive_pass_settings(dut, pr, fp, "em")
    await write_params(dut, pr, fp)
    await RisingEdge(dut.clk)
    core = hasattr(dut, "k_active")
    if core and tb.sink is not None:
        tb.sink.pause = True  # the statistics wait: the pass stays in flight after CalProb drains
    if case == "setting_change_after_write":  # calprob: the PEs hold the copy taken at the write
        dut.g_shift.value = (int(dut.g_shift.value) + 1) % 48
    tb.source.send_nowait(AxiStreamFrame(tdata=pack_rows(z, pr.bw_z)))
    # calprob: points in its pipeline; kmem_core: every point through CalProb, the pass not ended
    await ClockCycles(dut.clk, 12 if not core else z.shape[0] + 150)
    if case == "param_write_mid_pass":
        await write_params(dut, pr, fp)
    elif case == "setting_change_mid_pass":
        dut.g_shift.value = (int(dut.g_shift.value) + 1) % 48
    await ClockCycles(dut.clk, 200)
    raise AssertionError(f"contract case {case}: the simulation went on; the RTL's check did not fire")
