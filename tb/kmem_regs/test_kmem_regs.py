"""kmem_regs (control): the AXI-Lite register file against the register map of rtl/kmem_regs.rdl
(pymodel.core.regmap) - every register of the compiled map walked through the decode (reset value,
read-back of its rw bits, SLVERR on read-only ones, DECERR on every unmapped offset); read/write/strobes
of every RW register, SLVERR on read-only registers and on writes while busy (STATUS.REFUSED), the
one-cycle start pulse, DONE and the error bits from the sequencer, write-1-to-clear, the interrupt;
AXI-Lite channel pauses."""

from __future__ import annotations

from pathlib import Path

import cocotb
import pytest
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiLiteBus, AxiLiteMaster, AxiResp
from common import TB as BaseTB
from common import pause, run_module

from pymodel.core import regmap

HERE = Path(__file__).resolve().parent
RW = {"N": 0xFFFFFFFF, "K": 0xFFFF, "G_SHIFT": 0x3F, "A_SHIFT": 0x3F, "KM_SHIFT": 0x3F, "PTS_LO": 0xFFFFFFFF,
      "PTS_HI": 0xFFFFFFFF, "PAR_LO": 0xFFFFFFFF, "PAR_HI": 0xFFFFFFFF, "STAT_LO": 0xFFFFFFFF, "STAT_HI": 0xFFFFFFFF}
RO = ["ID", "VERSION", "CONFIG0", "CONFIG1", "CYCLES", "DROPPED"]


class TB(BaseTB):
    def __init__(self, dut):
        super().__init__(dut, sources=(), sinks=(), start_high=False)
        self.axil = AxiLiteMaster(AxiLiteBus.from_prefix(dut, "s_axil"), dut.clk, dut.rst)
        self.starts = 0
        self.mon = None

    async def count_starts(self):
        while True:
            await RisingEdge(self.dut.clk)
            self.starts += int(self.dut.start.value)

    async def reset(self):
        await super().reset(busy=0, pass_begin=0, pass_end=0, err_cfg=0, err_rd=0, err_wr=0, cycles=0x12345678,
                            dropped=77)
        if self.mon is None:
            self.mon = cocotb.start_soon(self.count_starts())

    async def wr(self, name, value, strb_bytes=None):
        off = regmap.offset(name)
        data = int(value).to_bytes(4, "little")
        if strb_bytes is not None:
            off, data = off + strb_bytes[0], data[strb_bytes[0]:strb_bytes[1]]
        return (await self.axil.write(off, data)).resp

    async def rd(self, name):
        r = await self.axil.read(regmap.offset(name), 4)
        assert r.resp == AxiResp.OKAY, name
        return int.from_bytes(r.data, "little")

    async def pulse(self, sig, **values):
        d = self.dut
        for k, v in values.items():
            getattr(d, k).value = v
        getattr(d, sig).value = 1
        await RisingEdge(d.clk)
        getattr(d, sig).value = 0


@cocotb.test()
@cocotb.parametrize(pauses=[None, pause])
async def run_test_registers(dut, pauses):
    tb = TB(dut)
    if pauses:
        for ch in (tb.axil.write_if.aw_channel, tb.axil.write_if.w_channel, tb.axil.write_if.b_channel,
                   tb.axil.read_if.ar_channel, tb.axil.read_if.r_channel):
            ch.set_pause_generator(pauses())
    await tb.reset()
    assert await tb.rd("ID") == regmap.id_value()
    assert await tb.rd("CYCLES") == 0x12345678 and await tb.rd("DROPPED") == 77
    vals = {}
    for name, mask in RW.items():
        v = int(tb.rng.integers(0, 1 << 32))
        assert await tb.wr(name, v) == AxiResp.OKAY
        vals[name] = v & mask
    for name, want in vals.items():
        assert await tb.rd(name) == want, name
    # one byte lane
    assert await tb.wr("N", 0xAB << 16, strb_bytes=(2, 3)) == AxiResp.OKAY
    assert await tb.rd("N") == (vals["N"] & ~0xFF0000) | 0xAB0000
    for name in RO:
        before = await tb.rd(name)
        assert await tb.wr(name, 0xFFFFFFFF) == AxiResp.SLVERR, name
        assert await tb.rd(name) == before
    assert (await tb.axil.read(0xF0, 4)).resp == AxiResp.DECERR
    assert (await tb.axil.write(0xF0, bytes(4))).resp == AxiResp.DECERR
    assert await tb.rd("STATUS") == 0  # nothing refused: read-only writes are not "while busy"
    # ALG and IRQ_EN read back; START reads 0 and pulses once
    ctrl = regmap.bit("CTRL", "START") | regmap.bit("CTRL", "ALG") | regmap.bit("CTRL", "IRQ_EN")
    assert await tb.wr("CTRL", ctrl) == AxiResp.OKAY
    await ClockCycles(dut.clk, 2)
    assert tb.starts == 1 and int(dut.alg.value) == 1
    assert await tb.rd("CTRL") == regmap.bit("CTRL", "ALG") | regmap.bit("CTRL", "IRQ_EN")
    # CTRL's fields live in byte 0: a write that strobes only byte 1 changes nothing and starts nothing
    assert await tb.wr("CTRL", 0xFF00 | regmap.bit("CTRL", "START"), strb_bytes=(1, 2)) == AxiResp.OKAY
    await ClockCycles(dut.clk, 2)
    assert tb.starts == 1
    assert await tb.rd("CTRL") == regmap.bit("CTRL", "ALG") | regmap.bit("CTRL", "IRQ_EN")


@cocotb.test()
async def run_test_every_register_of_the_map(dut):
    """Register by register, from the SystemRDL map alone: what a driver written from the C header
    or the IP-XACT file would see. Idle, so no write is refused for being busy."""
    tb = TB(dut)
    await tb.reset()
    for r in regmap.registers():
        # after reset: every bit with a reset value in the map has it (the others come from the IP)
        known = sum(f.mask for f in r.fields if f.reset is not None) if r.fields else \
            (0xFFFFFFFF if r.reset is not None else 0)
        want = sum(f.reset << f.lsb for f in r.fields if f.reset is not None) if r.fields else (r.reset or 0)
        before = await tb.rd(r.name)
        assert before & known == want, f"{r.name}: reset {before:#x}, map says {want:#x} over {known:#x}"
    for r in regmap.registers():
        before = await tb.rd(r.name)
        # all ones (every bit of the mask, exactly), then a random word
        for v in (0xFFFFFFFF, int(tb.rng.integers(0, 1 << 32))):
            resp = await tb.wr(r.name, v)
            if not r.writable:
                assert resp == AxiResp.SLVERR, r.name
                assert await tb.rd(r.name) == before, r.name
                continue
            assert resp == AxiResp.OKAY, r.name
            # rw bits read back; wo bits read 0; w1c bits (0 after reset, the sequencer idle) stay 0
            got = await tb.rd(r.name)
            assert got == v & r.write_mask, f"{r.name}: wrote {v:#x}, read {got:#x}, map's rw bits {r.write_mask:#x}"
    mapped = {r.offset for r in regmap.registers()}
    for off in range(0, 1 << regmap.addr_width(), 4):
        if off not in mapped:
            assert (await tb.axil.read(off, 4)).resp == AxiResp.DECERR, hex(off)
            assert (await tb.axil.write(off, bytes(4))).resp == AxiResp.DECERR, hex(off)
    assert await tb.rd("STATUS") & regmap.bit("STATUS", "REFUSED") == 0


@cocotb.test()
async def run_test_busy_status_irq(dut):
    tb = TB(dut)
    await tb.reset()
    assert await tb.wr("CTRL", regmap.bit("CTRL", "IRQ_EN")) == AxiResp.OKAY
    assert await tb.wr("N", 100) == AxiResp.OKAY
    dut.busy.value = 1
    await tb.pulse("pass_begin")
    for name in list(RW) + ["CTRL"]:
        assert await tb.wr(name, 5) == AxiResp.SLVERR, name
    assert await tb.rd("N") == 100
    st = await tb.rd("STATUS")
    assert st & regmap.bit("STATUS", "BUSY") and st & regmap.bit("STATUS", "REFUSED")
    assert tb.starts == 0
    assert await tb.wr("STATUS", regmap.bit("STATUS", "REFUSED")) == AxiResp.OKAY  # allowed while busy
    assert not await tb.rd("STATUS") & regmap.bit("STATUS", "REFUSED")
    # end of pass with a read error: DONE, ERR_RD, the interrupt
    assert not int(dut.irq.value)
    dut.busy.value = 0
    await tb.pulse("pass_end", err_rd=1)
    dut.err_rd.value = 0
    st = await tb.rd("STATUS")
    assert st & regmap.bit("STATUS", "DONE") and st & regmap.bit("STATUS", "ERR_RD")
    assert not st & (regmap.bit("STATUS", "ERR_CFG") | regmap.bit("STATUS", "ERR_WR"))
    assert int(dut.irq.value)
    assert await tb.wr("STATUS", regmap.bit("STATUS", "DONE")) == AxiResp.OKAY
    await RisingEdge(dut.clk)
    assert not int(dut.irq.value)
    assert await tb.rd("STATUS") & regmap.bit("STATUS", "ERR_RD")  # errors stay until the next pass
    await tb.pulse("pass_begin")
    assert await tb.rd("STATUS") == 0
    # IRQ_EN off: DONE without the interrupt
    assert await tb.wr("CTRL", 0) == AxiResp.OKAY
    await tb.pulse("pass_end", err_cfg=1)
    assert await tb.rd("STATUS") & regmap.bit("STATUS", "ERR_CFG")
    assert not int(dut.irq.value)


@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_kmem_regs(sim):
    run_module(sim, "kmem_regs", HERE, parameters={"K_MAX": 16})
