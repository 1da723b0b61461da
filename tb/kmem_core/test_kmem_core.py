"""kmem_core: whole passes, K-means then EM, against pymodel.core.ip.run_pass integer for integer
(the statistics block of numerics section 9); idle x backpressure; a real scene; the
throughput bound N - 1 + LATENCY + 7 + (K + 1) * 8 cycles."""

from __future__ import annotations

import dataclasses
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
    write_params,
)
from common import TB as BaseTB

from pymodel.apps import scenes
from pymodel.core import fixed, ip, layout, spec
from pymodel.core.quant import Grid

HERE = Path(__file__).resolve().parent

MASK64 = (1 << 64) - 1


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, byte_lanes=1)
        self.k_max = int(dut.K_MAX.value)
        self.pr = spec.preset(os.environ["GAME_PRESET"])

    async def reset(self):
        await super().reset(alg=0, k_active=self.k_max, g_shift=self.pr.sh_g, a_shift=0, km_shift=0, param_wr_en=0)

    async def load(self, fp, alg, k_active):
        """What kmem_top does: the pass settings (registers), then the parameter loader, one component per clock."""
        pr, d = self.pr, self.dut
        drive_pass_settings(d, pr, fp, "km" if alg else "em")
        await write_params(d, pr, fp)
        d.alg.value = alg
        d.k_active.value = k_active
        await RisingEdge(d.clk)

    async def run_pass(self, z, fp, alg, k_active):
        pr = self.pr
        words = pack_rows(z, pr.bw_z)
        self.source.send_nowait(AxiStreamFrame(tdata=words))
        rx = await self.sink.recv()
        act = dataclasses.replace(fp, mu=fp.mu[:k_active], rstd=fp.rstd[:k_active], w=fp.w[:k_active])
        st = ip.run_pass(pr, z, act, "km" if alg else "em")
        want = [int(v) & MASK64 for v in np.frombuffer(layout.pack_stats(st), dtype="<i8")]
        got = list(rx.tdata)
        assert len(got) == len(want)
        bad = [(i // 8, i % 8, a, b) for i, (a, b) in enumerate(zip(got, want, strict=True)) if a != b]
        assert not bad, f"pass alg={alg}: (record, word, got, want) {bad[:6]}"
        return st


@cocotb.test()
@cocotb.parametrize(**STALLS)
async def run_test_passes(dut, idle, backpressure):
    tb = TB(dut)
    await tb.start(idle, backpressure)
    rng = tb.rng
    k = tb.k_max
    fp = random_params(tb.pr, rng, k)
    z = random_points(tb.pr, rng, 200, fp)
    await tb.load(fp, 1, k)
    await tb.run_pass(z, fp, 1, k)
    await tb.load(fp, 0, k)
    st = await tb.run_pass(z, fp, 0, k)
    assert st.dropped > 0  # the far points of random_points
    if k > 1:
        await tb.load(fp, 0, k - 1)
        await tb.run_pass(z[:50], fp, 0, k - 1)
    await tb.run_pass(z[:1], fp, 0, k - 1 if k > 1 else 1)  # a single point
    assert tb.sink.empty()


@cocotb.test()
async def run_test_scene_schedule_and_throughput(dut):
    """Two K-means and two EM passes of Algorithm 3 on the room scene, the PS in Python."""
    tb = TB(dut)
    await tb.reset()
    pr, k = tb.pr, tb.k_max
    pts = scenes.room(600, seed=1)
    res = fixed.fit(pts, k, pr.name, km_iters=2, em_iters=2, keep_stats=True, track_ll=False)
    z = Grid.fit(pts, pr.bw_z).quantize_points(pts)
    latency = spec.core_latency(k)
    for i, (alg, hw) in enumerate(zip(res.algs, res.params_hw, strict=True)):
        a = 1 if alg == "km" else 0
        await tb.load(hw, a, k)
        task = cocotb.start_soon(tb.run_pass(z, hw, a, k))
        if i == len(res.algs) - 1:
            n = z.shape[0]
            await first_transfer(dut, "s_axis")
            _, edges = await edges_until(dut, "m_axis", (k + 1) * 8)
            bound = n - 1 + latency + spec.COLLECT_STAT_READOUT_START + (k + 1) * 8
            assert edges <= bound, f"pass of {n} points took {edges} cycles, bound {bound}"
            dut._log.info("pass of %d points at K=%d: %d cycles (bound %d)", n, k, edges, bound)
        st = await task
        assert st.equal(res.stats[i])



CASES = [("exp5", 8), ("exp2", 4)]


@pytest.mark.parametrize("preset,k_max", CASES, ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_kmem_core(sim, preset, k_max, monkeypatch):
    run_module(sim, "kmem_core", HERE, preset=preset, k_max=k_max, monkeypatch=monkeypatch)
