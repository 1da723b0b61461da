"""Shared cocotb helpers for the AXI-stream testbenches (imported by tb/<module>/test_*.py)."""

from __future__ import annotations

import itertools

import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, RisingEdge
from cocotbext.axi import AxiStreamBus, AxiStreamSink, AxiStreamSource


class TB:
    """Clock, reset and cocotbext-axi stream models on a DUT with s_axis_* in and m_axis_* out."""

    def __init__(self, dut):
        self.dut = dut
        self.width = int(dut.DATA_WIDTH.value)
        Clock(dut.clk, 4, unit="ns").start()
        self.source = AxiStreamSource(AxiStreamBus.from_prefix(dut, "s_axis"), dut.clk, dut.rst)
        self.sink = AxiStreamSink(AxiStreamBus.from_prefix(dut, "m_axis"), dut.clk, dut.rst)

    def set_idle_generator(self, gen=None):
        if gen:
            self.source.set_pause_generator(gen())

    def set_backpressure_generator(self, gen=None):
        if gen:
            self.sink.set_pause_generator(gen())

    async def reset(self):
        self.dut.rst.value = 1
        await ClockCycles(self.dut.clk, 3)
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
    from pymodel import fixed

    lo, hi = -(1 << (pr.bw_mu - 1)), (1 << (pr.bw_mu - 1)) - 1
    mu = rng.integers(lo, hi + 1, size=(k, 3))
    sigma = np.exp(rng.uniform(np.log(0.5), np.log(40.0), size=(k, 3))) * 2.0 ** (pr.bw_z - 8)
    rstd = np.clip(np.round(2.0**pr.f_rstd / sigma), 1, pr.rstd_max).astype(np.int64)
    w = rng.integers(1, pr.w_max + 1, size=k)
    mu[0], rstd[0], w[0] = hi, pr.rstd_max, pr.w_max  # extremes
    if k > 1:
        mu[1], rstd[1], w[1] = lo, 1, 0
    km = tuple(int(v) for v in rng.integers(0, pr.axis_shift_max + 1, 3))
    fp = fixed.FixedParams(mu=mu, rstd=rstd, w=w, a_shift=int(rng.integers(0, pr.sh_A_max + 3)), km_shift=km)
    fp.g_frac = fixed.choose_g_frac(pr, fp)
    return fp


def drive_pass_settings(dut, pr, fp, alg: str) -> None:
    """Drive g_shift, a_shift and km_shift of a datapath module from the register values the PS
    would write (pymodel.fixed.pass_registers). a_shift must be set before the parameters are
    written: A is formed then."""
    from pymodel import fixed

    regs = fixed.pass_registers(pr, fp, alg)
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
