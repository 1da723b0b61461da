"""Whole frames on the RTL: the Python PS (tb/kmem_ps.py) runs Algorithm 3 on kmem_top.

The schedule and every PS step are pymodel.core.fixed.fit's (grid, quantisation, equal-interval
initial means or a warm start, UpdateParam, the per-pass G_SHIFT, the convergence stop); only the pass itself is
the hardware's: points written to DDR once, then per pass the parameter block, the registers,
START, the interrupt, CYCLES and the statistics block. Driven by pymodel.hw.cosim through a job folder
(pymodel.hw.jobdir: the settings and the points in, the record and the map out, one line per pass).
The bit-exact check runs in the host process (pymodel.hw.cosim), not here, so that the model's
numpy work does not share this process (and its GIL) with the simulator: with the check on,
every pass's inputs and statistics go to a pass record in the job folder (the quantised points
once), and the host compares them with pymodel.core.ip.run_pass while the simulator runs on. If the
host finds a mismatch it aborts the job, and the next pass stops the frame.
The DUT is kmem_sys (tb/hdl): kmem_top on a Verilog DDR model, so no AXI beat runs Python.
"""

from __future__ import annotations

import os
import time

import cocotb
import numpy as np
from cocotb.task import bridge, resume
from cocotb.triggers import Timer
from kmem_ps import ERR_MASK, KmemPS

from pymodel.core import fixed, ip, spec
from pymodel.hw.jobdir import ENV as JOB_ENV
from pymodel.hw.jobdir import JobDir


class HardwarePasses:
    """pass_fn for pymodel.core.fixed.fit: one pass on the RTL; its record for the host's check."""

    def __init__(self, ps: KmemPS, job: JobDir, check: bool, corrupt_pass: int | None = None):
        self.ps, self.job, self.check = ps, job, check
        self.corrupt_pass = corrupt_pass  # tests of the checker: flip one statistic of this pass
        self.loaded = None
        self.cycles: list[int] = []
        self.t_hw = 0.0  # wall time of the hardware passes (simulator + AXI models + register traffic)

    async def run(self, z: np.ndarray, hw: ip.FixedParams, alg: str) -> ip.Stats:
        ps, i = self.ps, len(self.cycles)
        why = self.job.abort_reason()
        if why:
            raise AssertionError(why)
        t0 = time.perf_counter()
        if self.loaded is not z:
            ps.place(z.shape[0], hw.k)
            ps.load_points(z)
            self.loaded = z
            if self.check:  # fixed.fit quantises the points once per frame
                self.job.write_points(z)
        a = 1 if alg == "km" else 0
        res = await ps.run_pass(z, hw, a, load_points=False)
        if res.status & ERR_MASK:
            raise AssertionError(f"pass {i} ({alg}): STATUS 0x{res.status:x}")
        self.cycles.append(res.cycles)
        self.t_hw += time.perf_counter() - t0
        if i == self.corrupt_pass:
            res.stats.tau[hw.k - 1, 2] ^= 1
        if self.check:
            self.job.write_pass(i, alg, hw, res.stats)
        self.job.log_progress(i, alg, res.cycles)
        return res.stats


@cocotb.test()
async def run_frame(dut):
    job = JobDir(os.environ[JOB_ENV])
    settings, pts = job.read_job()
    pr = spec.preset(settings["preset"])
    n, k = pts.shape[0], int(settings["k"])
    ps = KmemPS(dut, pr.name)
    await ps.reset()
    hwp = HardwarePasses(ps, job, bool(settings["check"]), settings.get("corrupt_pass"))
    t0 = time.perf_counter()
    try:
        res = await bridge(fixed.fit)(pts, k, pr.name, int(settings["km_iters"]), int(settings["em_iters"]),
                                      tol=settings["tol"], init=settings["init"], seed=int(settings["seed"]),
                                      g_rule=settings["g_rule"], track_ll=bool(settings["track_ll"]),
                                      pass_fn=resume(hwp.run), start=job.read_start())
    except Exception as e:
        job.write_error(f"{type(e).__name__}: {e}")
        raise
    wall = time.perf_counter() - t0
    # the simulator alone: the same DUT for one pass worth of cycles with Python idle
    idle_cycles = max(hwp.cycles) if hwp.cycles else 0
    t1 = time.perf_counter()
    await Timer(idle_cycles * ps.period_ns, "ns")
    t_idle = time.perf_counter() - t1
    out = {
        "n": n, "k": k, "preset": pr.name, "k_max": ps.k_max, "data_width": ps.beat * 8,
        "algs": res.algs, "loglik": res.loglik, "empty": res.empty, "dropped": res.dropped,
        "change": res.change, "stop": res.stop,
        "cycles": hwp.cycles,
        "grid": res.grid.as_dict(), "extra": res.extra,
        "wall_s": {"frame": wall, "hw_passes": hwp.t_hw, "ps_other": wall - hwp.t_hw,
                   "idle_sim_cycles": idle_cycles, "idle_sim_s": t_idle},
    }
    job.write_result(out, res.params)
