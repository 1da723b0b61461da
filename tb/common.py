"""Shared cocotb helpers for the AXI-stream testbenches (imported by tb/<module>/test_*.py)."""

from __future__ import annotations

import itertools
import random

import cocotb
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, FallingEdge, ReadOnly, RisingEdge
from cocotbext.axi import AxiStreamBus, AxiStreamFrame, AxiStreamSink, AxiStreamSource


class TB:
    """The set-up every module testbench shares: a 4 ns clock, synchronous reset, cocotbext-axi
    stream endpoints named by bus prefix, pause generators on every stream, and a numpy generator
    seeded from cocotb's RANDOM_SEED (logged, so a failure can be replayed with GAME_SEED).

    ``sources`` / ``sinks``: the s_axis-style prefixes the TB drives / receives; ``self.source`` and
    ``self.sink`` are the first of each. ``byte_lanes=1`` treats a wide tdata as one word per beat
    (the datapath's buses), None lets cocotbext-axi split it into bytes; a dict sets it per prefix.
    ``reset(**inputs)`` holds the given DUT inputs while reset is high. Module testbenches subclass
    it and add their models.
    """

    PERIOD_NS = 4

    def __init__(self, dut, sources=("s_axis",), sinks=("m_axis",), byte_lanes: int | dict | None = None,
                 start_high: bool = True):
        self.dut = dut
        Clock(dut.clk, self.PERIOD_NS, unit="ns").start(start_high=start_high)

        def lanes(prefix):  # one value for all endpoints, or per prefix
            v = byte_lanes.get(prefix) if isinstance(byte_lanes, dict) else byte_lanes
            return {} if v is None else {"byte_lanes": v}

        self.sources = {p: AxiStreamSource(AxiStreamBus.from_prefix(dut, p), dut.clk, dut.rst, **lanes(p))
                        for p in sources}
        self.sinks = {p: AxiStreamSink(AxiStreamBus.from_prefix(dut, p), dut.clk, dut.rst, **lanes(p))
                      for p in sinks}
        self.source = next(iter(self.sources.values()), None)
        self.sink = next(iter(self.sinks.values()), None)
        self.rng = np.random.default_rng(cocotb.RANDOM_SEED)
        dut._log.info("numpy seed %d (replay: GAME_SEED=%d)", cocotb.RANDOM_SEED, cocotb.RANDOM_SEED)

    @property
    def width(self) -> int:
        return int(self.dut.DATA_WIDTH.value)

    def set_idle_generator(self, gen=None):
        """Pauses (1 = pause) on every stream the TB drives; each source gets its own generator."""
        if gen:
            for src in self.sources.values():
                src.set_pause_generator(gen())

    def set_backpressure_generator(self, gen=None):
        """tready low (1 = pause) on every stream the TB receives."""
        if gen:
            for snk in self.sinks.values():
                snk.set_pause_generator(gen())

    async def start(self, idle=None, backpressure=None, **inputs):
        """Reset (``inputs`` held meanwhile), then the stall pattern of a test case (STALLS)."""
        await self.reset(**inputs)
        self.set_idle_generator(idle)
        self.set_backpressure_generator(backpressure)

    async def reset(self, reset_cycles: int = 3, **inputs):
        """Reset for ``reset_cycles`` clocks with ``inputs`` (DUT signal name -> value) driven, then one
        edge. (The count has a name no port has: a DUT may well have an input called ``cycles``.)"""
        self.dut.rst.value = 1
        for name, value in inputs.items():
            getattr(self.dut, name).value = value
        await ClockCycles(self.dut.clk, reset_cycles)
        self.dut.rst.value = 0
        await RisingEdge(self.dut.clk)


def pause():
    """A fixed, irregular pause pattern (1 = pause) for idle and backpressure generators."""
    return itertools.cycle([1, 1, 0, 1, 0, 0, 0, 1])


def random_frames(tb, count, rnd):
    """count frames of 1..12 words of random bytes, from the random.Random ``rnd``."""
    nbytes = tb.width // 8
    return [bytes(rnd.getrandbits(8) for _ in range(nbytes * rnd.randint(1, 12))) for _ in range(count)]


def transferred(dut, prefix: str) -> int:
    """1 if the stream ``prefix`` (e.g. "s_axis") completes a transfer on the edge just awaited."""
    return int(getattr(dut, f"{prefix}_tvalid").value) & int(getattr(dut, f"{prefix}_tready").value)


async def first_transfer(dut, prefix: str) -> None:
    """Wait for the edge of the first transfer on ``prefix``."""
    while not transferred(dut, prefix):
        await RisingEdge(dut.clk)


async def edges_until(dut, prefix: str, n: int) -> tuple[int, int]:
    """From the current edge, count edges until ``n`` transfers have happened on ``prefix``.

    Returns (edges to the first transfer, edges to the n-th), so a stream that moves one
    word per clock gives (f, f + n - 1).
    """
    first, edges, seen = None, 0, 0
    while seen < n:
        await RisingEdge(dut.clk)
        edges += 1
        if transferred(dut, prefix):
            seen += 1
            if first is None:
                first = edges
    return first, edges


# ------------------------------------------------------------------ datapath stimulus (numerics presets)
def random_params(pr, rng, k):
    """FixedParams for k components of preset pr: sigmas from half a unit to 40 units of an 8-bit
    grid, component 0 at the top of every range, component 1 at the bottom with w = 0; A_SHIFT
    anywhere up to 2 beyond sh_A_max (the IP clamps it) and KM_SHIFT anywhere in its range."""
    from pymodel.core import fixed, ip

    lo, hi = -(1 << (pr.bw_mu - 1)), (1 << (pr.bw_mu - 1)) - 1
    mu = rng.integers(lo, hi + 1, size=(k, 3))
    sigma = np.exp(rng.uniform(np.log(0.5), np.log(40.0), size=(k, 3))) * 2.0 ** (pr.bw_z - 8)
    rstd = np.clip(np.round(2.0**pr.f_rstd / sigma), 1, pr.rstd_max).astype(np.int64)
    w = rng.integers(1, pr.w_max + 1, size=k)
    mu[0], rstd[0], w[0] = hi, pr.rstd_max, pr.w_max  # extremes
    if k > 1:
        mu[1], rstd[1], w[1] = lo, 1, 0
    km = tuple(int(v) for v in rng.integers(0, pr.axis_shift_max + 1, 3))
    fp = ip.FixedParams(mu=mu, rstd=rstd, w=w, a_shift=int(rng.integers(0, pr.sh_A_max + 3)), km_shift=km)
    fp.g_frac = fixed.choose_g_frac(pr, fp)
    return fp


def drive_pass_settings(dut, pr, fp, alg: str) -> None:
    """Drive g_shift, a_shift and km_shift of a datapath module from the register values the PS
    would write (pymodel.core.ip.pass_registers). a_shift must be set before the parameters are
    written: A is formed then."""
    from pymodel.core import ip

    regs = ip.pass_registers(pr, fp, alg)
    dut.g_shift.value = regs["G_SHIFT"]
    dut.a_shift.value = regs["A_SHIFT"]
    dut.km_shift.value = regs["KM_SHIFT"]


def random_points(pr, rng, n, fp):
    """Half the points near the components (within ~1.5 sigma), a quarter anywhere, a quarter at the range limits."""
    lo, hi = -(1 << (pr.bw_z - 1)), (1 << (pr.bw_z - 1)) - 1
    which = rng.integers(0, fp.k, n // 2)
    sigma = 2.0**pr.f_rstd / fp.rstd[which]
    near = (fp.mu[which] << pr.sh_mu) + np.round(rng.normal(size=(n // 2, 3)) * 1.5 * sigma).astype(np.int64)
    anyw = rng.integers(lo, hi + 1, (n // 4, 3))
    edge = rng.choice([lo, hi], size=(n - n // 2 - n // 4, 3))
    return np.clip(np.vstack([near, anyw, edge]), lo, hi).astype(np.int64)


# ------------------------------------------------------------------ packing and the parameter port
def pack(row, width: int) -> int:
    """Fields (two's complement, ``width`` bits each, field 0 lowest) -> one bus word."""
    m = (1 << width) - 1
    return sum((int(v) & m) << (i * width) for i, v in enumerate(row))


def pack_rows(rows, width: int) -> list[int]:
    return [pack(row, width) for row in rows]


def unpack_rows(words, width: int, fields: int) -> np.ndarray:
    """Bus words -> (len(words), fields) unsigned fields of ``width`` bits."""
    m = (1 << width) - 1
    return np.array([[(int(w) >> (i * width)) & m for i in range(fields)] for w in words], dtype=np.int64)


async def write_params(dut, pr, fp) -> None:
    """Drive the parameter write port (param_wr_*) with FixedParams fp, one component per clock."""
    for k in range(fp.k):
        dut.param_wr_en.value = 1
        dut.param_wr_k.value = k
        dut.param_wr_mu.value = pack(fp.mu[k], pr.bw_mu)
        dut.param_wr_rstd.value = pack(fp.rstd[k], pr.bw_rstd)
        dut.param_wr_w.value = int(fp.w[k])
        await RisingEdge(dut.clk)
    dut.param_wr_en.value = 0


# ------------------------------------------------------------------ scaffolding every module testbench shares
# the stall cases every stream testbench crosses: @cocotb.parametrize(**STALLS)
STALLS = {"idle": [None, pause], "backpressure": [None, pause]}


def run_module(sim: str, toplevel: str, test_dir, *, preset: str | None = None, k_max: int = 1, monkeypatch=None,
               parameters: dict | None = None, sources=None) -> None:
    """Build ``toplevel`` and run its cocotb tests (tb/<toplevel>/test_<toplevel>.py) on ``sim``.

    With ``preset``, the Verilog parameters come from the spec (spec.rtl_parameters, K_MAX =
    ``k_max``) updated with ``parameters``, and the testbench reads the preset from GAME_PRESET.
    The sources default to the module's list in pymodel.hw.simenv."""
    from pymodel.core import spec
    from pymodel.hw.simenv import rtl_sources, run_cocotb

    params = dict(parameters or {})
    if preset is not None:
        monkeypatch.setenv("GAME_PRESET", preset)
        params = {**spec.rtl_parameters(toplevel, preset, k_max), **params}
    run_cocotb(sim=sim, toplevel=toplevel, test_module=f"test_{toplevel}", test_dir=test_dir, parameters=params,
               sources=sources or rtl_sources(toplevel))


# ------------------------------------------------------------------ stream plumbing checks (axis_fifo, axis_register)
def words_of(tb, n: int, base: int = 0) -> list[bytes]:
    """n one-beat frames, word i filled with the byte base + i."""
    nbytes = tb.width // 8
    return [bytes([(base + i) & 0xFF]) * nbytes for i in range(n)]


async def check_order(tb, idle, backpressure, frames: int) -> None:
    """Random frames leave in order and intact under the stall pattern."""
    await tb.start(idle, backpressure)
    rnd = random.Random(cocotb.RANDOM_SEED)
    sent = random_frames(tb, frames, rnd)
    for f in sent:
        await tb.source.send(AxiStreamFrame(f))
    for f in sent:
        assert bytes((await tb.sink.recv()).tdata) == f
    assert tb.sink.empty()


async def check_throughput(tb, latency: int, n: int = 64) -> None:
    """No stalls: n words leave within n + latency cycles of the first transfer."""
    await tb.reset()
    words = words_of(tb, n)
    for w in words:
        tb.source.send_nowait(AxiStreamFrame(w))
    await first_transfer(tb.dut, "s_axis")
    _, cycles = await edges_until(tb.dut, "m_axis", n)
    assert cycles <= n + latency, f"{n} words took {cycles} cycles"
    for w in words:
        assert bytes((await tb.sink.recv()).tdata) == w


async def check_holds(tb, capacity: int) -> None:
    """With the sink stopped exactly ``capacity`` words go in, then tready falls; none is lost."""
    await tb.reset()
    tb.sink.pause = True
    words = words_of(tb, capacity + 4, 0x10)
    for w in words:
        tb.source.send_nowait(AxiStreamFrame(w))
    accepted = 0
    for _ in range(capacity + 20):
        await RisingEdge(tb.dut.clk)
        accepted += transferred(tb.dut, "s_axis")
    assert int(tb.dut.s_axis_tready.value) == 0
    assert accepted == capacity, f"accepted {accepted} words with the sink stopped, capacity {capacity}"
    tb.sink.pause = False
    for w in words:
        assert bytes((await tb.sink.recv()).tdata) == w
    assert tb.sink.empty()


async def check_reset_mid_stream(tb, fill: int) -> None:
    """Reset with ``fill`` words inside empties the module; the next stream passes unharmed."""
    await tb.reset()
    tb.sink.pause = True
    for w in words_of(tb, fill):
        await tb.source.send(AxiStreamFrame(w))
    await tb.source.wait()
    await tb.reset()
    tb.sink.clear()
    assert int(tb.dut.m_axis_tvalid.value) == 0
    tb.sink.pause = False
    frames = words_of(tb, 4, 0xC0)
    for f in frames:
        await tb.source.send(AxiStreamFrame(f))
    for f in frames:
        assert bytes((await tb.sink.recv()).tdata) == f
    await ClockCycles(tb.dut.clk, 5)
    assert tb.sink.empty()


# ------------------------------------------------------------------ the phi ROMs (phi_rom, phi_rom_lut)
class RomTB(TB):
    """A phi ROM: no reset and no streams, the base gives the clock and the seed. ``ports`` lists
    (address, data) signal names: rtl/phi_rom.v has a and b, rtl/phi_rom_lut.v one."""

    def __init__(self, dut, ports):
        from pymodel.core import spec

        super().__init__(dut, sources=(), sinks=())
        self.ports = ports
        self.size = 1 << int(dut.ADDR_WIDTH.value)
        self.lut = [int(v) for v in spec.phi_lut()]
        dut.en.value = 0
        for addr, _ in ports:
            getattr(dut, addr).value = 0

    async def cycle(self, addrs, en: bool) -> tuple[int | None, ...]:
        """Drive the addresses between edges, return the outputs after the next rising edge (None
        for an output register not yet loaded: X in the first cycles)."""
        await FallingEdge(self.dut.clk)
        for (addr, _), a in zip(self.ports, addrs, strict=True):
            getattr(self.dut, addr).value = a
        self.dut.en.value = int(en)
        await RisingEdge(self.dut.clk)
        await ReadOnly()
        return tuple(int(v) if v.is_resolvable else None
                     for v in (getattr(self.dut, data).value for _, data in self.ports))


async def check_rom_every_entry(tb: RomTB) -> None:
    """Every entry on every port, one read per clock, two enabled edges of latency: port a counts up,
    port b (if any) down."""
    assert tb.size == len(tb.lut)
    n = len(tb.ports)
    for i in range(tb.size + 1):
        addrs = (i % tb.size, tb.size - 1 - i % tb.size)[:n]
        got = await tb.cycle(addrs, True)
        if i >= 1:  # the word addressed one edge earlier
            want = (tb.lut[i - 1], tb.lut[tb.size - i])[:n]
            assert got == want, f"entry {i - 1}: {got}"
    assert tb.lut[-1] == 0  # the entry CalProb clamps larger indices to


async def check_rom_enable_holds(tb: RomTB, rng: random.Random) -> None:
    """With en low every register holds; random addresses and enables against a two-deep model."""
    n = len(tb.ports)
    first, second = (3, 200)[:n], (7, 9)[:n]
    await tb.cycle(first, True)
    read = tuple(tb.lut[a] for a in first)  # in the first register
    held = await tb.cycle(second, True)
    assert held == read
    read = tuple(tb.lut[a] for a in second)
    for _ in range(20):  # en low: new addresses, old data in both registers
        assert await tb.cycle([rng.randrange(tb.size) for _ in range(n)], False) == held
    for _ in range(500):
        addrs, en = [rng.randrange(tb.size) for _ in range(n)], rng.random() < 0.7
        got = await tb.cycle(addrs, en)
        if en:
            held, read = read, tuple(tb.lut[a] for a in addrs)
        assert got == held, f"addresses {addrs} en={en}: {got}"
