"""Whole frames on the RTL: the Python PS (tb/kmem_ps.py) runs Algorithm 3 on kmem_top.

The schedule and every PS step are pymodel.fixed.fit's (grid, quantisation, equal-interval
initial means, UpdateParam, the per-pass G_SHIFT, the convergence stop); only the pass itself is
the hardware's: points written to DDR once, then per pass the parameter block, the registers,
START, the interrupt, CYCLES and the statistics block. After every pass the block is compared
with pymodel.fixed.run_pass integer for integer; a mismatch fails the run with the pass number,
component and field. Driven by pymodel.cosim through $GAME_JOB (a folder with job.json and
points.npy); writes result.json and map.npz there, and one line per pass to progress.txt.
The DUT is kmem_sys (tb/hdl): kmem_top on a Verilog DDR model, so no AXI beat runs Python.
"""

from __future__ import annotations

import json
import os
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cocotb
import numpy as np
from cocotb.task import bridge, resume
from cocotb.triggers import Timer
from kmem_ps import ERR_MASK, KmemPS

from pymodel import fixed, spec


class HardwarePasses:
    """pass_fn for pymodel.fixed.fit: one pass on the RTL, checked against the model."""

    def __init__(self, ps: KmemPS, pr, check: bool, progress: Path | None, corrupt_pass: int | None = None):
        self.ps, self.pr, self.check = ps, pr, check
        self.corrupt_pass = corrupt_pass  # tests of the checker: flip one statistic of this pass
        self.progress = progress
        self.loaded = None
        self.cycles: list[int] = []
        self.t_hw = 0.0  # wall time of the hardware passes (simulator + AXI models + register traffic)
        self.t_check = 0.0  # the bit-exact model's passes
        self.mismatches = 0
        # the model's pass runs in a thread while the simulator runs the next pass (numpy releases the
        # GIL in its large operations); a mismatch is raised one pass later, naming its own pass
        self.pool = ThreadPoolExecutor(max_workers=1)
        self.pending = None

    def _check(self, i: int, alg: str, z, hw, got: fixed.Stats) -> None:
        t1 = time.perf_counter()
        want = fixed.run_pass(self.pr, z, hw, alg)
        self.t_check += time.perf_counter() - t1
        bad = want.mismatches(got)
        if bad:
            self.mismatches += len(bad)
            more = f" and {len(bad) - 1} more" if len(bad) > 1 else ""
            raise AssertionError(f"pass {i} ({alg}): RTL statistics differ from the model "
                                 f"(model vs RTL) at {bad[0]}{more}")

    def finish(self) -> None:
        """Wait for the last pass's check (raises its mismatch)."""
        if self.pending is not None:
            p, self.pending = self.pending, None
            p.result()

    async def run(self, z: np.ndarray, hw: fixed.FixedParams, alg: str) -> fixed.Stats:
        ps, i = self.ps, len(self.cycles)
        t0 = time.perf_counter()
        if self.loaded is not z:
            ps.place(z.shape[0], hw.k)
            ps.load_points(z)
            self.loaded = z
        a = 1 if alg == "km" else 0
        res = await ps.run_pass(z, hw, a, load_points=False)
        if res.status & ERR_MASK:
            raise AssertionError(f"pass {i} ({alg}): STATUS 0x{res.status:x}")
        self.cycles.append(res.cycles)
        self.t_hw += time.perf_counter() - t0
        if i == self.corrupt_pass:
            res.stats.tau[hw.k - 1, 2] ^= 1
        if self.check:
            self.finish()
            self.pending = self.pool.submit(self._check, i, alg, z, hw, res.stats)
        if self.progress:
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
    hwp = HardwarePasses(ps, pr, bool(job["check"]), job_dir / "progress.txt", job.get("corrupt_pass"))
    t0 = time.perf_counter()
    try:
        res = await bridge(fixed.fit)(pts, k, pr.name, int(job["km_iters"]), int(job["em_iters"]),
                                      tol=job["tol"], init=job["init"], seed=int(job["seed"]),
                                      g_rule=job["g_rule"], track_ll=bool(job["track_ll"]), pass_fn=resume(hwp.run))
        hwp.finish()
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
        "cycles": hwp.cycles, "checked": bool(job["check"]), "mismatches": hwp.mismatches,
        "grid": {"offset": list(g.offset), "fl": g.fl, "bw": g.bw}, "z_saturated": res.extra["z_saturated"],
        "wall_s": {"frame": wall, "hw_passes": hwp.t_hw, "model_check_overlapped": hwp.t_check,
                   "ps_other": wall - hwp.t_hw,
                   "idle_sim_cycles": idle_cycles, "idle_sim_s": t_idle},
    }
    np.savez(job_dir / "map.npz", pi=res.params.pi, mu=res.params.mu, var=res.params.var)
    (job_dir / "result.json").write_text(json.dumps(out, indent=1))
