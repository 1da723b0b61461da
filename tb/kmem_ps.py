"""The processing system in Python: DDR model and register driver for kmem_top.

:class:`Ddr` is the memory behind the IP's AXI4 master (a cocotbext-axi ``AxiSlave`` target):
a byte array pre-filled with a guard pattern, with optional failing address ranges (their
accesses answer SLVERR) and a log of every access. :class:`KmemPS` owns it and an
``AxiLiteMaster`` on the register port: it lays out the point buffer, the parameter block and
the statistics block (docs/numerics.md section 9), programs the registers by name from the
register map of rtl/kmem_regs.rdl (pymodel.core.regmap), starts a pass, waits for the interrupt and reads
the statistics back.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import cocotb
import fcov
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, RisingEdge, with_timeout
from cocotbext.axi import AxiBus, AxiLiteBus, AxiLiteMaster, AxiResp, AxiSlave

from pymodel.core import ip, layout, regmap, spec

GUARD = 0xA5
ALIGN = int(spec.raw()["limits"]["addr_align"])
ERR_MASK = regmap.bit("STATUS", "ERR_CFG") | regmap.bit("STATUS", "ERR_RD") | regmap.bit("STATUS", "ERR_WR")


class Ddr:
    """Byte-addressed memory for ``AxiSlave(target=...)``."""

    def __init__(self, size: int, fill: int = GUARD):
        self.mem = bytearray([fill]) * size
        self.size = size
        self.fail: list[tuple[int, int, str]] = []  # (start, end, "r"/"w"/"rw")
        self.reads: list[tuple[int, int]] = []
        self.writes: list[tuple[int, int]] = []

    def _failing(self, address: int, length: int, kind: str) -> bool:
        return any(kind in k and address < e and address + length > s for s, e, k in self.fail)

    async def read(self, address: int, length: int) -> bytes:
        self.reads.append((address, length))
        if address + length > len(self.mem) or self._failing(address, length, "r"):
            raise OSError(f"read error at 0x{address:x}")
        return bytes(self.mem[address:address + length])

    async def write(self, address: int, data: bytes) -> None:
        self.writes.append((address, len(data)))
        if address + len(data) > len(self.mem) or self._failing(address, len(data), "w"):
            raise OSError(f"write error at 0x{address:x}")
        self.mem[address:address + len(data)] = data

    def load(self, address: int, data: bytes) -> None:
        self.mem[address:address + len(data)] = data

    def dump(self, address: int, length: int) -> bytes:
        return bytes(self.mem[address:address + length])


class BackdoorDdr:
    """The Verilog ddr_model's word array (tb/hdl/ddr_model.v, instance ``ddr`` of kmem_sys), read and
    written through the simulator: the frames' fast path, where no beat goes through Python."""

    def __init__(self, mem, beat: int, words: int):
        self.words, self.beat = mem, beat
        self.size = words * beat

    def _word(self, i: int) -> bytes:
        v = self.words[i].value
        return (int(v) if v.is_resolvable else 0).to_bytes(self.beat, "little")  # never written: X

    def load(self, address: int, data: bytes) -> None:
        b = self.beat
        first, end = address // b, (address + len(data) + b - 1) // b
        if end * b > self.size:
            raise ValueError(f"0x{address:x}+{len(data)} is beyond the DDR model ({self.size} bytes)")
        buf = bytearray(self._word(first)) if address % b else bytearray()
        buf += data
        if len(buf) % b:
            buf += self._word(end - 1)[len(buf) % b:]
        for j, i in enumerate(range(first, end)):
            self.words[i].value = int.from_bytes(buf[j * b:(j + 1) * b], "little")

    def dump(self, address: int, length: int) -> bytes:
        b = self.beat
        first, end = address // b, (address + length + b - 1) // b
        raw = b"".join(self._word(i) for i in range(first, end))
        off = address - first * b
        return raw[off:off + length]


@dataclass
class Buffers:
    pts: int
    par: int
    stat: int


def align_up(x: int, a: int = ALIGN) -> int:
    return (x + a - 1) // a * a


@dataclass
class PassResult:
    status: int
    cycles: int
    dropped: int
    stats: ip.Stats | None


class KmemPS:
    """Drive one kmem_top instance (``dut``) from Python, as the ARM PS would."""

    def __init__(self, dut, preset: str, ddr_size: int = 1 << 20, period_ns: int = 4):
        """``dut`` is kmem_top (DDR = :class:`Ddr` behind cocotbext-axi's AxiSlave) or kmem_sys (DDR =
        the Verilog ddr_model, reached through :class:`BackdoorDdr`; ``ddr_size`` is then its build's)."""
        self.dut = dut
        self.pr = spec.preset(preset)
        self.k_max = int(dut.K_MAX.value)
        self.beat = int(dut.DATA_WIDTH.value) // 8
        Clock(dut.clk, period_ns, unit="ns", impl="gpi").start(start_high=False)
        self.period_ns = period_ns
        self.rng = np.random.default_rng(cocotb.RANDOM_SEED)  # logged, as every TB's (tb/common.py)
        dut._log.info("numpy seed %d (replay: GAME_SEED=%d)", cocotb.RANDOM_SEED, cocotb.RANDOM_SEED)
        self.axil = AxiLiteMaster(AxiLiteBus.from_prefix(dut, "s_axil"), dut.clk, dut.rst)
        models = [self.axil.read_if, self.axil.write_if]
        if hasattr(dut, "m_axi_arvalid"):
            self.ddr = Ddr(ddr_size)
            self.axi = AxiSlave(AxiBus.from_prefix(dut, "m_axi"), dut.clk, dut.rst, target=self.ddr)
            models += [self.axi.read_if, self.axi.write_if]
        else:
            self.ddr = BackdoorDdr(dut.ddr.mem, self.beat, int(dut.DDR_WORDS.value))
            self.axi = None
        for model in models:
            model.log.setLevel(logging.WARNING)  # they log every burst at INFO
        self.bufs: Buffers | None = None

    # -------------------------------------------------------------- pauses (1 = pause)
    def set_memory_pauses(self, gen=None) -> None:
        """Memory-side idle: gaps on R and B (the slave drives them)."""
        if gen:
            self.axi.read_if.r_channel.set_pause_generator(gen())
            self.axi.write_if.b_channel.set_pause_generator(gen())
            fcov.sample_stall(["axi_r", "axi_b"])

    def set_memory_backpressure(self, gen=None) -> None:
        """Memory-side backpressure: ready low on AR, AW and W."""
        if gen:
            self.axi.read_if.ar_channel.set_pause_generator(gen())
            self.axi.write_if.aw_channel.set_pause_generator(gen())
            self.axi.write_if.w_channel.set_pause_generator(gen())
            fcov.sample_stall(["axi_ar", "axi_aw", "axi_w"])

    def set_register_pauses(self, gen=None) -> None:
        if gen:
            for ch in (self.axil.write_if.aw_channel, self.axil.write_if.w_channel, self.axil.write_if.b_channel,
                       self.axil.read_if.ar_channel, self.axil.read_if.r_channel):
                ch.set_pause_generator(gen())
            fcov.sample_stall(["axil"])

    async def reset(self, cycles: int = 4) -> None:
        self.dut.rst.value = 1
        await ClockCycles(self.dut.clk, cycles)
        self.dut.rst.value = 0
        await ClockCycles(self.dut.clk, 2)

    # -------------------------------------------------------------- registers
    async def write_reg(self, name: str, value: int) -> AxiResp:
        r = await self.axil.write(regmap.offset(name), int(value & 0xFFFFFFFF).to_bytes(4, "little"))
        return r.resp

    async def read_reg(self, name: str) -> int:
        r = await self.axil.read(regmap.offset(name), 4)
        if r.resp != AxiResp.OKAY:
            raise AssertionError(f"read of {name} answered {r.resp.name}")
        value = int.from_bytes(r.data, "little")
        if name == "STATUS":
            fcov.sample_status(value)
        return value

    async def write_regs(self, **values) -> None:
        for name, v in values.items():
            resp = await self.write_reg(name, v)
            if resp != AxiResp.OKAY:
                raise AssertionError(f"write of {name} answered {resp.name}")

    async def write_addr(self, which: str, addr: int) -> None:
        await self.write_regs(**{f"{which}_LO": addr & 0xFFFFFFFF, f"{which}_HI": addr >> 32})

    # -------------------------------------------------------------- memory layout
    def place(self, n: int, k: int, base: int = 0x1000, gap: int = 256) -> Buffers:
        """Point buffer, parameter block and statistics block, 64-byte aligned, guard gaps between."""
        pts = align_up(base)
        par = align_up(pts + n * self.pr.point_bytes + gap)
        stat = align_up(par + k * self.pr.param_bytes + gap)
        end = stat + self.pr.stats_block_bytes(k) + gap
        size = self.ddr.size
        if end > size:
            raise ValueError(f"DDR model of {size} bytes is too small for N={n}, K={k}")
        self.bufs = Buffers(pts, par, stat)
        return self.bufs

    def load_points(self, z: np.ndarray) -> None:
        self.ddr.load(self.bufs.pts, layout.pack_points(self.pr, z))

    def load_params(self, fp: ip.FixedParams) -> None:
        self.ddr.load(self.bufs.par, layout.pack_params(self.pr, fp))

    def read_stats(self, k: int) -> ip.Stats:
        return layout.unpack_stats(self.ddr.dump(self.bufs.stat, self.pr.stats_block_bytes(k)), k)

    # -------------------------------------------------------------- passes
    async def program(self, n: int, k: int, shifts: dict | None = None) -> None:
        """N, K, the pass settings (G_SHIFT, A_SHIFT, KM_SHIFT: pymodel.core.ip.pass_registers; 0 if
        not given) and the three base addresses."""
        b = self.bufs
        shifts = shifts or {"G_SHIFT": 0, "A_SHIFT": 0, "KM_SHIFT": 0}
        await self.write_regs(N=n, K=k, **shifts)
        await self.write_addr("PTS", b.pts)
        await self.write_addr("PAR", b.par)
        await self.write_addr("STAT", b.stat)

    async def start(self, alg: int, irq: bool = True) -> AxiResp:
        ctrl = regmap.bit("CTRL", "START") | (regmap.bit("CTRL", "ALG") if alg else 0)
        ctrl |= regmap.bit("CTRL", "IRQ_EN") if irq else 0
        return await self.write_reg("CTRL", ctrl)

    async def wait_done(self, timeout_cycles: int) -> int:
        """Wait for the interrupt (fails loudly after timeout_cycles), clear DONE, return STATUS."""
        if not int(self.dut.irq.value):
            await with_timeout(RisingEdge(self.dut.irq), timeout_cycles * self.period_ns, "ns")
        status = await self.read_reg("STATUS")
        await self.write_regs(STATUS=regmap.bit("STATUS", "DONE"))
        return status

    async def poll_done(self, timeout_cycles: int, every: int = 16) -> int:
        """Polling fallback without the interrupt."""
        waited = 0
        while True:
            status = await self.read_reg("STATUS")
            if status & regmap.bit("STATUS", "DONE"):
                await self.write_regs(STATUS=regmap.bit("STATUS", "DONE"))
                return status
            if waited > timeout_cycles:
                raise TimeoutError(f"no DONE after {waited} cycles (STATUS 0x{status:x})")
            await ClockCycles(self.dut.clk, every)
            waited += every

    async def run_pass(self, z: np.ndarray, fp: ip.FixedParams, alg: int, timeout_cycles: int | None = None,
                       irq: bool = True, load_points: bool = True) -> PassResult:
        """Load points (unless already there) and parameters, program, start, wait; return status,
        CYCLES, DROPPED and the statistics block."""
        n, k = z.shape[0], fp.k
        if self.bufs is None:
            self.place(n, k)
        if load_points:
            self.load_points(z)
        self.load_params(fp)
        await self.program(n, k, ip.pass_registers(self.pr, fp, "km" if alg else "em"))
        resp = await self.start(alg, irq=irq)
        if resp != AxiResp.OKAY:
            raise AssertionError(f"START answered {resp.name}")
        timeout = timeout_cycles or 4 * (n + 16 * k) + 2000
        status = await (self.wait_done(timeout) if irq else self.poll_done(timeout))
        cycles = await self.read_reg("CYCLES")
        dropped = await self.read_reg("DROPPED")
        ok = not status & ERR_MASK
        stats = self.read_stats(k) if ok else None
        fcov.sample_pass(self.pr, z, fp, alg, self.k_max, stats, dropped)
        return PassResult(status, cycles, dropped, stats)


def model_stats(pr, z, fp, alg) -> ip.Stats:
    return ip.run_pass(pr, z, fp, "km" if alg else "em")


def assert_stats_equal(got: ip.Stats, want: ip.Stats, what: str = "") -> None:
    bad = want.mismatches(got)
    assert not bad, f"{what}: statistics differ from the model: {bad[:6]}"
