"""calprob: g (EM) and D (K-means) per component equal pymodel.core.ip.calprob_em / calprob_km
integer for integer; idle x backpressure; parameter extremes (RStd 1 and max, w 0 and max,
means at the range limits), points at the range limits, G_SHIFT over its whole range, throughput
and latency."""

from __future__ import annotations

import os
from pathlib import Path

import cocotb
import numpy as np
import pytest
from cocotb.triggers import RisingEdge
from cocotbext.axi import AxiStreamFrame
from common import (
    STALLS,
    drive_pass_settings,
    edges_until,
    first_transfer,
    pack_rows,
    random_params,
    random_points,
    run_module,
    unpack_rows,
    write_params,
)
from common import TB as BaseTB

from pymodel.core import ip, spec

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
LATENCY = spec.CALPROB_LATENCY  # rtl/calprob.v header


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, byte_lanes=1)
        self.k_max = int(dut.K_MAX.value)
        self.pr = spec.preset(os.environ["GAME_PRESET"])
        self.bw_v = self.pr.bw_v

    async def reset(self):
        await super().reset(alg=0, g_shift=self.pr.sh_g, a_shift=0, km_shift=0, param_wr_en=0)

    async def load(self, fp: ip.FixedParams):
        """The pass settings (both modes' fields: this TB runs EM and K-means on one load), then the parameters."""
        pr, d = self.pr, self.dut
        drive_pass_settings(d, pr, fp, "em")
        await write_params(d, pr, fp)
        await RisingEdge(d.clk)

    async def run(self, z, fp, alg):
        pr = self.pr
        self.dut.alg.value = alg
        words = pack_rows(z, pr.bw_z)
        self.source.send_nowait(AxiStreamFrame(tdata=words))
        rx = await self.sink.recv()
        got = unpack_rows(rx.tdata, self.bw_v, self.k_max)
        if alg == 0:  # the EM word {L, g}
            want = (ip.calprob_far(pr, z, fp) << pr.bw_g) | ip.calprob_em(pr, z, fp)
        else:
            want = ip.calprob_km(pr, z, fp.mu, fp.km_shift)
        bad = np.argwhere(got != want)
        assert bad.size == 0, f"{len(bad)} mismatches (alg {alg}), first (point, k, got, want): " + str(
            [(int(i), int(j), int(got[i, j]), int(want[i, j])) for i, j in bad[:5]])


@cocotb.test()
@cocotb.parametrize(**STALLS)
async def run_test_both_modes(dut, idle, backpressure):
    tb = TB(dut)
    await tb.start(idle, backpressure)
    rng = tb.rng
    fp = random_params(tb.pr, rng, tb.k_max)
    await tb.load(fp)
    z = random_points(tb.pr, rng, 160, fp)
    await tb.run(z, fp, 0)
    await tb.run(z, fp, 1)
    fp = random_params(tb.pr, rng, tb.k_max)  # reload between passes
    await tb.load(fp)
    await tb.run(random_points(tb.pr, rng, 60, fp), fp, 0)
    assert tb.sink.empty()


@cocotb.test()
async def run_test_g_shift_range(dut):
    """G_SHIFT across its whole range (0 ... sh_g_max), not only where the PS's rule puts it: only
    at small shifts does g depend on A Phi's low bits (the LUT-built partial product among them)."""
    tb = TB(dut)
    await tb.reset()
    pr, rng = tb.pr, np.random.default_rng(11)
    shifts = [0, pr.sh_g_max, *(int(s) for s in rng.choice(np.arange(1, pr.sh_g_max), 8, replace=False))]
    # A Phi's low partial product (A's bits below the 26 the DSP48E2 takes, times Phi; rtl/calprob_pe.v)
    low_width = pr.bw_A - 26 + pr.bw_Phi
    resolved = 0  # g values neither 0 nor saturated, at shifts below the low partial product's width
    for s in shifts:
        # random components only (random_params' first two are its extremes: A at its top, A = 0)
        ex = random_params(pr, rng, tb.k_max + 2)
        fp = ip.FixedParams(mu=ex.mu[2:], rstd=ex.rstd[2:], w=ex.w[2:], a_shift=ex.a_shift, km_shift=ex.km_shift)
        fp.g_frac = ip.a_frac(pr, fp) + pr.f_Phi - s
        await tb.load(fp)
        z = random_points(pr, rng, 80, fp)
        await tb.run(z, fp, 0)
        g = ip.calprob_em(pr, z, fp)
        if s < low_width:
            resolved += int(np.count_nonzero((g > 0) & (g < pr.g_max)))
    assert resolved > 0, "no g value was resolved at a small shift: the case tests nothing there"
    assert tb.sink.empty()


@cocotb.test()
async def run_test_throughput_and_latency(dut):
    tb = TB(dut)
    await tb.reset()
    rng = np.random.default_rng(3)
    fp = random_params(tb.pr, rng, tb.k_max)
    await tb.load(fp)
    n = 50
    task = cocotb.start_soon(tb.run(random_points(tb.pr, rng, n, fp), fp, 0))
    await first_transfer(dut, "s_axis")
    first, last = await edges_until(dut, "m_axis", n)
    assert first == LATENCY, f"latency {first}, documented {LATENCY}"
    assert last == first + n - 1
    await task



# A Phi is A's high 26 bits times Phi in one multiplier plus its low 6 bits times Phi from LUTs
# (A_DSP27 = 1, the default); "exp5-4-a_dsp270" is A's two halves in two multipliers, as on 18 x 18
# multipliers (ECP5). Each PE's third phi look-up reads the table in logic and its first two share a
# block RAM (PHI_LOGIC = 1, the default); the phi_logic cases map the look-ups the other three ways:
# all in block RAM, pairs across PEs and the last ROM's second port unused (0, K_MAX = 3), one a PE
# in block RAM, pairs across PEs (2), none (3)
CASES = [("exp5", 4, {}), ("exp2", 2, {}), ("exp4", 3, {}), ("exp3", 1, {}), ("exp5", 4, {"A_DSP27": 0}),
         ("exp5", 3, {"PHI_LOGIC": 0}), ("exp5", 3, {"PHI_LOGIC": 2}), ("exp5", 2, {"PHI_LOGIC": 3})]


@pytest.mark.parametrize("preset,k_max,params", CASES,
                         ids=[f"{p}-{k}" + "".join(f"-{n.lower()}{v}" for n, v in q.items()) for p, k, q in CASES])
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_calprob(sim, preset, k_max, params, monkeypatch):
    run_module(sim, "calprob", HERE, preset=preset, k_max=k_max, monkeypatch=monkeypatch, parameters=params)
