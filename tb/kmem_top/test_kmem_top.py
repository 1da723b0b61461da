"""kmem_top: the whole IP driven as the PS drives it (tb/kmem_ps.py), DDR = cocotbext-axi AxiSlave
over a guarded byte array, registers over AxiLiteMaster, the statistics block compared with
pymodel.core.ip.run_pass integer for integer after every pass.

Covered: K-means and EM passes with memory idle x backpressure crossed on all five AXI channels
and pauses on the AXI-Lite channels; the interrupt and the polling fallback; bad configurations
(no memory access); SLVERR on reads of each buffer and on the statistics writes; refused writes
while busy; reset mid-pass; a randomized stress run; the cycle bound N + 9 K + L (docs/registers.md).
Every pass checks that no byte outside the statistics block changed."""

from __future__ import annotations

import itertools
import os
from pathlib import Path

import cocotb
import fcov
import numpy as np
import pytest
from cocotb.triggers import ClockCycles, RisingEdge, with_timeout
from cocotbext.axi import AxiResp
from common import pause, random_params, random_points, run_module
from kmem_ps import ERR_MASK, KmemPS, assert_stats_equal, model_stats

from pymodel.core import ip, regmap, spec

HERE = Path(__file__).resolve().parent

DONE = regmap.bit("STATUS", "DONE")


class TB(KmemPS):
    def __init__(self, dut):
        super().__init__(dut, os.environ["GAME_PRESET"])

    def snapshot(self) -> bytearray:
        return bytearray(self.ddr.mem)

    def check_guards(self, before: bytearray, k: int | None) -> None:
        """Every byte outside the statistics block (k records + trailer) is as it was."""
        after = self.ddr.mem
        if k is not None:
            s, e = self.bufs.stat, self.bufs.stat + self.pr.stats_block_bytes(k)
            before = before[:s] + after[s:e] + before[e:]
        if before != after:
            diff = next(i for i, (a, b) in enumerate(zip(before, after, strict=True)) if a != b)
            raise AssertionError(f"memory outside the statistics block changed (first at 0x{diff:x})")

    async def checked_pass(self, z, fp, alg, what="", irq=True):
        self.load_points(z)
        self.load_params(fp)
        before = self.snapshot()
        res = await self.run_pass(z, fp, alg, irq=irq)
        assert not res.status & ERR_MASK, f"{what}: STATUS 0x{res.status:x}"
        want = model_stats(self.pr, z, fp, alg)
        assert_stats_equal(res.stats, want, what)
        assert res.dropped == want.dropped
        self.check_guards(before, fp.k)
        return res


def setup(dut, n, k):
    tb = TB(dut)
    fp = random_params(tb.pr, tb.rng, k)
    z = random_points(tb.pr, tb.rng, n, fp)
    tb.place(n, k)
    return tb, fp, z


@cocotb.test()
@cocotb.parametrize(mem_idle=[None, pause], mem_backpressure=[None, pause])
async def run_test_passes(dut, mem_idle, mem_backpressure):
    tb, fp, z = setup(dut, 301, int(dut.K_MAX.value))
    tb.set_memory_pauses(mem_idle)
    tb.set_memory_backpressure(mem_backpressure)
    if mem_idle and mem_backpressure:
        tb.set_register_pauses(pause)
    await tb.reset()
    assert await tb.read_reg("ID") == regmap.id_value()
    await tb.checked_pass(z, fp, 1, "K-means")
    res = await tb.checked_pass(z, fp, 0, "EM")
    assert res.stats.dropped > 0  # random_points puts some far from every component
    await tb.checked_pass(z[:1], fp, 0, "one point", irq=False)


@cocotb.test()
async def run_test_id_and_config(dut):
    tb = TB(dut)
    await tb.reset()
    pr = tb.pr
    assert await tb.read_reg("ID") == regmap.id_value()
    v = await tb.read_reg("VERSION")
    assert regmap.get("VERSION", "SPEC", v) == spec.raw()["version"]
    assert regmap.get("VERSION", "REV", v) == regmap.ip_revision()
    c0 = await tb.read_reg("CONFIG0")
    assert regmap.get("CONFIG0", "K_MAX", c0) == tb.k_max
    assert regmap.get("CONFIG0", "LOG2_N_MAX", c0) == pr.log2_n_max
    assert regmap.get("CONFIG0", "BEAT_BYTES", c0) == tb.beat
    c1 = await tb.read_reg("CONFIG1")
    for f, want in (("BW_Z", pr.bw_z), ("BW_MU", pr.bw_mu), ("BW_RSTD", pr.bw_rstd), ("BW_PI", pr.bw_pi),
                    ("BW_G", pr.bw_g), ("BW_R", pr.bw_r)):
        assert regmap.get("CONFIG1", f, c1) == want, f
    # read-only and unmapped registers
    assert await tb.write_reg("ID", 0) == AxiResp.SLVERR
    assert await tb.write_reg("CYCLES", 5) == AxiResp.SLVERR
    r = await tb.axil.read(0xFC, 4)
    assert r.resp == AxiResp.DECERR
    w = await tb.axil.write(0xFC, bytes(4))
    assert w.resp == AxiResp.DECERR
    # byte strobes: write only byte 1 of N
    await tb.write_regs(N=0x11223344)
    await tb.axil.write(regmap.offset("N") + 1, b"\xaa")
    assert await tb.read_reg("N") == 0x1122AA44
    assert not tb.ddr.reads and not tb.ddr.writes


@cocotb.test()
async def run_test_bad_config(dut):
    """Each bad setting: ERR_CFG, DONE and the interrupt, no memory access; then a good pass."""
    k_max = int(dut.K_MAX.value)
    tb, fp, z = setup(dut, 64, k_max)
    await tb.reset()
    n_max = 1 << tb.pr.log2_n_max
    c0 = await tb.read_reg("CONFIG0")
    top = 1 << regmap.get("CONFIG0", "ADDR_WIDTH", c0)
    good = dict(N=64, K=k_max)
    cases = [
        ("K = 0", dict(K=0)), ("K = K_MAX + 1", dict(K=k_max + 1)), ("K = 0xFFFF", dict(K=0xFFFF)),
        ("N = 0", dict(N=0)), ("N = N_MAX + 1", dict(N=n_max + 1)), ("N = 2^32 - 1", dict(N=0xFFFFFFFF)),
        ("points misaligned", dict(PTS_LO=tb.bufs.pts + 4)), ("params misaligned", dict(PAR_LO=tb.bufs.par + 32)),
        ("stats misaligned", dict(STAT_LO=tb.bufs.stat + 1)),
        ("stats beyond the address space", dict(STAT_HI=(top >> 32) + 1)),
        ("points run past the top", dict(PTS_LO=(top - 64) & 0xFFFFFFFF, PTS_HI=(top - 64) >> 32)),
    ]
    for what, regs in cases:
        await tb.program(64, k_max)
        await tb.write_regs(**{**good, **regs})
        assert await tb.start(1) == AxiResp.OKAY
        status = await tb.wait_done(200)
        assert status & regmap.bit("STATUS", "ERR_CFG"), f"{what}: STATUS 0x{status:x}"
        assert not status & regmap.bit("STATUS", "BUSY")
        assert not tb.ddr.reads and not tb.ddr.writes, f"{what}: memory was accessed"
    await tb.program(64, k_max)
    await tb.checked_pass(z, fp, 1, "after the bad configurations")


@cocotb.test()
@cocotb.parametrize(where=["params", "points", "stats"])
async def run_test_axi_errors(dut, where):
    """SLVERR on a read of the parameter block / point buffer, or on a statistics write."""
    k_max = int(dut.K_MAX.value)
    tb, fp, z = setup(dut, 700, k_max)
    await tb.reset()
    b, pr = tb.bufs, tb.pr
    rng = {"params": (b.par, b.par + 1), "points": (b.pts + 300 * pr.point_bytes, b.pts + 301 * pr.point_bytes),
           "stats": (b.stat + 64, b.stat + 65)}[where]
    tb.ddr.fail = [(rng[0], rng[1], "w" if where == "stats" else "r")]
    tb.load_points(z)
    tb.load_params(fp)
    before = tb.snapshot()
    res = await tb.run_pass(z, fp, 0)
    bit = "ERR_WR" if where == "stats" else "ERR_RD"
    assert res.status & regmap.bit("STATUS", bit), f"STATUS 0x{res.status:x}"
    assert not res.status & regmap.bit("STATUS", "BUSY")
    if where == "stats":
        s, e = b.stat, b.stat + pr.stats_block_bytes(k_max)
        assert all(s <= a and a + n <= e for a, n in tb.ddr.writes)
        tb.check_guards(before, k_max)
    else:
        assert not tb.ddr.writes, "a read error must not let the statistics be written"
        tb.check_guards(before, None)
    # no hang, nothing left behind: the next pass is exact
    tb.ddr.fail = []
    await tb.checked_pass(z, fp, 0, f"after the {where} error")


@cocotb.test()
async def run_test_refused_while_busy(dut):
    k_max = int(dut.K_MAX.value)
    tb, fp, z = setup(dut, 2000, k_max)
    tb.set_memory_pauses(pause)  # a longer pass
    await tb.reset()
    tb.load_points(z)
    tb.load_params(fp)
    await tb.program(z.shape[0], k_max, ip.pass_registers(tb.pr, fp, "km"))
    assert await tb.start(1) == AxiResp.OKAY
    await ClockCycles(dut.clk, 20)
    assert await tb.read_reg("STATUS") & regmap.bit("STATUS", "BUSY")
    for name, v in (("N", 5), ("K", 1), ("G_SHIFT", 3), ("A_SHIFT", 1), ("KM_SHIFT", 0x15), ("PTS_LO", 0),
                    ("STAT_HI", 1), ("CTRL", 1)):
        assert await tb.write_reg(name, v) == AxiResp.SLVERR, name
    assert await tb.read_reg("N") == z.shape[0]
    assert await tb.read_reg("K") == k_max
    status = await tb.wait_done(20000)
    assert status & regmap.bit("STATUS", "REFUSED")
    assert not status & ERR_MASK
    assert_stats_equal(tb.read_stats(k_max), model_stats(tb.pr, z, fp, 1), "refused writes")
    await tb.write_regs(STATUS=regmap.bit("STATUS", "REFUSED"))
    assert not await tb.read_reg("STATUS") & regmap.bit("STATUS", "REFUSED")


@cocotb.test()
@cocotb.parametrize(at=[30, 400])
async def run_test_reset_mid_pass(dut, at):
    """Reset (IP and memory together) during the parameter load or the points; the next pass works."""
    k_max = int(dut.K_MAX.value)
    tb, fp, z = setup(dut, 1500, k_max)
    await tb.reset()
    tb.load_points(z)
    tb.load_params(fp)
    await tb.program(z.shape[0], k_max)
    await tb.start(0)
    await ClockCycles(dut.clk, at)
    await tb.reset()
    assert await tb.read_reg("STATUS") == 0
    await tb.program(z.shape[0], k_max)
    await tb.checked_pass(z, fp, 0, "after reset")


@cocotb.test()
async def run_test_throughput(dut):
    """Memory at full rate: one point per clock, a pass within N + 9 K + L cycles (CYCLES register and
    the testbench's own count from the START write to the interrupt), several reads outstanding."""
    k_max = int(dut.K_MAX.value)
    n = 5000  # more than 4096 points: a "large N" pass of the functional coverage (tb/fcov.py)
    tb, fp, z = setup(dut, n, k_max)
    await tb.reset()
    ar = {"out": 0, "max": 0}

    async def count_outstanding():
        d = dut
        while True:
            await RisingEdge(d.clk)
            if int(d.m_axi_arvalid.value) and int(d.m_axi_arready.value):
                ar["out"] += 1
                ar["max"] = max(ar["max"], ar["out"])
            if int(d.m_axi_rvalid.value) and int(d.m_axi_rready.value) and int(d.m_axi_rlast.value):
                ar["out"] -= 1

    mon = cocotb.start_soon(count_outstanding())
    for alg in (1, 0):
        tb.load_points(z)
        tb.load_params(fp)
        await tb.program(n, k_max, ip.pass_registers(tb.pr, fp, "km" if alg else "em"))
        bound = spec.pass_cycle_bound(n, k_max, k_max)
        t0 = cocotb.utils.get_sim_time("ns")
        await tb.start(alg)
        # bounded, so that a pass that never ends (a lost point: tb/mutate.py's buffer mutation) fails the test
        await with_timeout(RisingEdge(dut.irq), 2 * bound * tb.period_ns, "ns")
        edges = int(round((cocotb.utils.get_sim_time("ns") - t0) / tb.period_ns))
        cycles = await tb.read_reg("CYCLES")
        await tb.write_regs(STATUS=DONE)
        dut._log.info("alg=%d: N=%d K=%d: CYCLES=%d, START-to-irq %d edges, bound %d", alg, n, k_max, cycles,
                      edges, bound)
        assert cycles <= bound, f"CYCLES {cycles} > bound {bound}"
        assert 0 <= edges - cycles <= 5, f"CYCLES {cycles} does not cover START..irq ({edges} edges)"
        st = tb.read_stats(k_max)
        assert_stats_equal(st, model_stats(tb.pr, z, fp, alg), "throughput pass")
        fcov.sample_pass(tb.pr, z, fp, alg, k_max, st, st.dropped)  # this pass bypasses run_pass
    mon.cancel()
    assert ar["max"] >= 2, f"at most {ar['max']} read burst(s) outstanding"


@cocotb.test()
async def run_test_kmeans_ties(dut):
    """K-means ties: two centres at the same place and points exactly midway between two others; every
    tied point goes to the lowest index (docs/numerics.md section 5), as in the model."""
    k_max = int(dut.K_MAX.value)
    tb = TB(dut)
    k = max(2, k_max)
    fp = random_params(tb.pr, tb.rng, k)
    lo, hi = -(1 << (tb.pr.bw_mu - 2)), (1 << (tb.pr.bw_mu - 2)) - 1
    fp.mu[:] = tb.rng.integers(lo, hi, (k, 3))
    fp.mu[0, :] &= ~1  # even coordinates: the midpoint of centres 0 and 1 is a grid point
    fp.mu[1, :] = fp.mu[0, :] + 2 * tb.rng.integers(-3, 4, 3)
    if k > 2:
        fp.mu[2] = fp.mu[1]  # a duplicated centre: every point nearest to it ties
    z_mid = (((fp.mu[0] + fp.mu[1]) // 2) << tb.pr.sh_mu)[None, :].repeat(8, axis=0)
    z = np.concatenate([z_mid, random_points(tb.pr, tb.rng, 120, fp)])
    d = np.sort(ip.calprob_km(tb.pr, z, fp.mu, fp.km_shift), axis=1)
    assert np.any(d[:, 0] == d[:, 1]), "the test set has no tie"
    tb.place(z.shape[0], k)
    await tb.reset()
    await tb.checked_pass(z, fp, 1, "K-means with ties")


@cocotb.test()
async def run_test_random(dut):
    """Random K, N, mode and pauses, passes back to back, the schedule logged by the seed."""
    k_max = int(dut.K_MAX.value)
    tb = TB(dut)
    rnd = tb.rng
    gens = [None, pause, lambda: itertools.cycle([0, 0, 0, 1])]
    tb.set_memory_pauses(gens[int(rnd.integers(3))])
    tb.set_memory_backpressure(gens[int(rnd.integers(3))])
    await tb.reset()
    for i in range(6):
        k = int(rnd.integers(1, k_max + 1))
        n = int(rnd.integers(1, 400))
        alg = int(rnd.integers(2))
        fp = random_params(tb.pr, rnd, k)
        z = random_points(tb.pr, rnd, max(n, 4), fp)[:n]
        tb.place(n, k, base=0x1000 + 64 * int(rnd.integers(0, 100)))
        await tb.checked_pass(z, fp, alg, f"random pass {i}: K={k} N={n} alg={alg}")


CASES = [("exp5", 8, 128), ("exp2", 4, 128), ("exp5", 4, 256)]
# the other presets through the whole IP (their datapath modules are tested at every preset; here the
# register file, GetData's packing and the statistics writer at their widths), on Icarus alone
OTHER_PRESETS = [("exp3", 2, 128), ("exp4", 2, 128), ("exp6", 2, 128)]


@pytest.mark.parametrize("preset,k_max,width", CASES, ids=lambda v: str(v))
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_kmem_top(sim, preset, k_max, width, monkeypatch):
    run_module(sim, "kmem_top", HERE, preset=preset, k_max=k_max, monkeypatch=monkeypatch,
               parameters={"DATA_WIDTH": width})


@pytest.mark.parametrize("preset,k_max,width", OTHER_PRESETS, ids=lambda v: str(v))
def test_kmem_top_other_presets(preset, k_max, width, monkeypatch):
    run_module("icarus", "kmem_top", HERE, preset=preset, k_max=k_max, monkeypatch=monkeypatch,
               parameters={"DATA_WIDTH": width})
