"""Whole frames on the RTL: the Python PS (tb/kmem_ps.py) runs Algorithm 3 on kmem_top.

The schedule and every PS step are pymodel.fixed.fit's (grid, quantisation, equal-interval
initial means, UpdateParam, the per-pass G_SHIFT, the convergence stop); only the pass itself is
the hardware's: points written to DDR once, then per pass the parameter block, the registers,
START, the interrupt, CYCLES and the statistics block. Driven by pymodel.cosim through $GAME_JOB
(a folder with job.json and points.npy); writes result.json and map.npz there, and one line per
pass to progress.txt.
The bit-exact check runs in the host process (pymodel.cosim), not here, so that the model's
numpy work does not share this process (and its GIL) with the simulator: with the check on,
every pass's inputs and statistics go to passes/NNNN.npz (the quantised points once, to z.npy),
and the host compares them with pymodel.fixed.run_pass while the simulator runs on. If the host
finds a mismatch it writes abort.txt, and the next pass stops the frame.
The DUT is kmem_sys (tb/hdl): kmem_top on a Verilog DDR model, so no AXI beat runs Python.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import cocotb
import numpy as np
from cocotb.task import bridge, resume
from cocotb.triggers import Timer
from kmem_ps import ERR_MASK, KmemPS

from pymodel import fixed, spec


class HardwarePasses:
    """pass_fn for pymodel.fixed.fit: one pass on the RTL; its record for the host's check."""

    def __init__(self, ps: KmemPS, job_dir: Path, check: bool, corrupt_pass: int | None = None):
        self.ps, self.job_dir, self.check = ps, job_dir, check
        self.corrupt_pass = corrupt_pass  # tests of the checker: flip one statistic of this pass
        self.progress = job_dir / "progress.txt"
        self.passes = job_dir / "passes"
        self.passes.mkdir(exist_ok=True)
        self.loaded = None
        self.cycles: list[int] = []
        self.t_hw = 0.0  # wall time of the hardware passes (simulator + AXI models + register traffic)

    def _record(self, i: int, alg: str, hw: fixed.FixedParams, st: fixed.Stats) -> None:
        tmp = self.passes / f".{i:04d}.npz"
        with tmp.open("wb") as f:
            np.savez(f, alg=alg, mu=hw.mu, rstd=hw.rstd, w=hw.w, g_frac=-1 if hw.g_frac is None else hw.g_frac,
                     a_shift=-1 if hw.a_shift is None else hw.a_shift, km_shift=np.asarray(hw.km_shift),
                     eta=st.eta, rho=st.rho, tau=st.tau, dropped=st.dropped, points=st.points)
        tmp.rename(self.passes / f"{i:04d}.npz")  # the host sees whole files only

    async def run(self, z: np.ndarray, hw: fixed.FixedParams, alg: str) -> fixed.Stats:
        ps, i = self.ps, len(self.cycles)
        abort = self.job_dir / "abort.txt"
        if abort.exists():
            raise AssertionError(abort.read_text())
        t0 = time.perf_counter()
        if self.loaded is not z:
            ps.place(z.shape[0], hw.k)
            ps.load_points(z)
            self.loaded = z
            if self.check:  # fixed.fit quantises the points once per frame
                np.save(self.job_dir / "z.npy", np.asarray(z, np.int64))
        a = 1 if alg == "km" else 0
        res = await ps.run_pass(z, hw, a, load_points=False)
        if res.status & ERR_MASK:
            raise AssertionError(f"pass {i} ({alg}): STATUS 0x{res.status:x}")
        self.cycles.append(res.cycles)
        self.t_hw += time.perf_counter() - t0
        if i == self.corrupt_pass:
            res.stats.tau[hw.k - 1, 2] ^= 1
        if self.check:
            self._record(i, alg, hw, res.stats)
        with self.progress.open("a") as f:
            f.write(f"{i} {alg} {res.cycles}\n")
        return res.stats


@cocotb.test()
async def run_frame(dut):
    job_dir = Path(os.environ["GAME_JOB"])
    job = json.loads((job_dir / "job.json").read_text())
    pts = np.load(job_dir / "points.npy")
    pr = spec.preset(job["preset"])
    n, k = pts.shape[0], int(job["k"])
    ps = KmemPS(dut, pr.name)
    await ps.reset()
    hwp = HardwarePasses(ps, job_dir, bool(job["check"]), job.get("corrupt_pass"))
    t0 = time.perf_counter()
    try:
        res = await bridge(fixed.fit)(pts, k, pr.name, int(job["km_iters"]), int(job["em_iters"]),
                                      tol=job["tol"], init=job["init"], seed=int(job["seed"]),
                                      g_rule=job["g_rule"], track_ll=bool(job["track_ll"]), pass_fn=resume(hwp.run))
    except Exception as e:
        (job_dir / "error.txt").write_text(f"{type(e).__name__}: {e}")
        raise
    wall = time.perf_counter() - t0
    # the simulator alone: the same DUT for one pass worth of cycles with Python idle
    idle_cycles = max(hwp.cycles) if hwp.cycles else 0
    t1 = time.perf_counter()
    await Timer(idle_cycles * ps.period_ns, "ns")
    t_idle = time.perf_counter() - t1
    g = res.grid
    out = {
        "n": n, "k": k, "preset": pr.name, "k_max": ps.k_max, "data_width": ps.beat * 8,
        "algs": res.algs, "loglik": res.loglik, "empty": res.empty, "dropped": res.dropped,
        "cycles": hwp.cycles,
        "grid": g.as_dict(), "extra": res.extra,
        "wall_s": {"frame": wall, "hw_passes": hwp.t_hw, "ps_other": wall - hwp.t_hw,
                   "idle_sim_cycles": idle_cycles, "idle_sim_s": t_idle},
    }
    np.savez(job_dir / "map.npz", pi=res.params.pi, mu=res.params.mu, var=res.params.var)
    (job_dir / "result.json").write_text(json.dumps(out, indent=1))
