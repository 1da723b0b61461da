"""Full-system co-simulation: whole frames of Algorithm 3 on the RTL (kmem_top), driven by the
Python PS of tb/kmem_ps.py under Icarus or Verilator, every pass checked bit-exact against
pymodel.core.fixed; and the frame-rate model built on the measured cycle counts.

:func:`fit` is the ``--backend rtl`` of ``game fit``: same inputs and outputs as
:func:`pymodel.core.fixed.fit` (it runs that very schedule, with the pass on the RTL), plus the
hardware record (cycles per pass, the check, the wall-time split).
"""

from __future__ import annotations

import os
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import fixed, ip, spec
from ..core.quant import Grid
from ..paths import TB
from .jobdir import ENV as JOB_ENV
from .jobdir import JobDir
from .simenv import rtl_sources, run_cocotb

TB_DIR = TB / "kmem_top"
HDL = TB / "hdl"
DATA_WIDTH = 128  # the ZCU102's HP ports
# the cocotb runner makes every signal public (--public-flat-rw), which costs Verilator most of its
# optimisations; the PS only needs the top level's ports and parameters (and the DDR model's array,
# marked public in its source)
VERILATOR_FAST = ["--no-public-flat-rw", "--public-depth", "1", "--public-params"]

# ------------------------------------------------------------------ the PS between passes (model, not measured)
# What a Cortex-A53 at 1.2 GHz does between two passes, per pass (docs/cosim.md states each figure):
PS_US = {
    "irq": 5.0,            # interrupt entry to the driver (Linux, UIO)
    "stats_read": 4.0,     # (K+1)*64 B = 8.3 KB at K = 128 from non-cached DDR
    "update_param": 13.0,  # UpdateParam: ~100 ns per component at K = 128
    "params_write": 1.0,   # 1 KB parameter block
    "registers": 2.0,      # ~10 AXI-Lite accesses at ~200 ns
}
PS_US_PER_PASS = sum(PS_US.values())
# with the convergence stop (pymodel.core.converge), per pass on top: the parameter change, a division
# and a logarithm per axis and component, ~25 ns per component at K = 128
PS_US_CONVERGE = 3.0
# once per frame: Eq. 10 grid and quantisation of N points (NEON, ~10 ns per point)
PS_NS_PER_POINT = 10.0
CLOCK_MHZ = 250.0


def default_k_max(k: int, sim: str) -> int:
    """The build's K_MAX: the full 128 on Verilator; on Icarus (slow at K_MAX = 128) the next
    power of two at or above K (at least 4)."""
    if sim == "verilator":
        return spec.k_max()
    return max(4, 1 << (k - 1).bit_length())


# From this K_MAX up, a frame on Icarus is impractical. Measured: at 128, `game fps --sim icarus --k-max
# 128 --n 2000` had not finished its first pass after 40 minutes (docs/cosim.md, "Use Verilator at
# K_MAX = 128"); the regression's Icarus builds (K_MAX = 8) take 3-6 minutes a frame and a K_MAX = 32
# `game fps` run finished (both in issue 12's fourteenth round). 64 was not measured: a judgment.
ICARUS_SLOW_K_MAX = 64


def slow_sim_warning(sim: str, k_max: int) -> str | None:
    """What to tell a user whose build will be impractically slow, or None."""
    if sim == "icarus" and k_max >= ICARUS_SLOW_K_MAX:
        # the largest K whose Icarus default build (default_k_max: a power of two) is below the threshold
        k_ok = 1 << ((ICARUS_SLOW_K_MAX - 1).bit_length() - 1)
        return (f"Icarus at K_MAX = {k_max} is impractically slow for a frame (at K_MAX = 128 one pass of "
                f"2,000 points had not finished after 40 minutes here: docs/cosim.md); use --sim verilator "
                f"(for K <= {k_ok}, the Icarus default K_MAX, the next power of two at or above K, "
                f"works too)")
    return None


def ddr_words(n_max: int, k_max: int, preset: str, data_width: int) -> int:
    """DDR model size (words) for the layout of KmemPS.place: points, parameters, statistics, gaps."""
    pr = spec.preset(preset)
    need = 0x1000 + n_max * pr.point_bytes + k_max * pr.param_bytes + pr.stats_block_bytes(k_max) + 4096
    words = need // (data_width // 8) + 1
    return 1 << (words - 1).bit_length()


def build_parameters(preset: str, k_max: int, data_width: int = DATA_WIDTH, n: int | None = None) -> dict:
    """kmem_sys parameters. The DDR model is sized for 2^17 points (enough for every frame here, one
    build for all of them) or for n if larger."""
    words = ddr_words(max(n or 0, 1 << 17), k_max, preset, data_width)
    return {**spec.rtl_parameters("kmem_top", preset, k_max), "DATA_WIDTH": data_width, "DDR_WORDS": words}


@dataclass
class RtlFit(fixed.FixedFit):
    hw: dict = field(default_factory=dict)


def frame_time(cycles: list[int], n: int, clock_mhz: float = CLOCK_MHZ, ps_us_per_pass: float = PS_US_PER_PASS,
               ps_ns_per_point: float = PS_NS_PER_POINT) -> dict:
    """Frame time and fps from measured cycles per pass: the IP alone (the paper's figure) and with
    the PS model between passes."""
    ip_ms = sum(cycles) / (clock_mhz * 1e3)
    ps_ms = len(cycles) * ps_us_per_pass / 1e3 + n * ps_ns_per_point / 1e6
    return {
        "clock_mhz": clock_mhz, "passes": len(cycles), "cycles_total": int(sum(cycles)),
        "ms_per_pass_mean": ip_ms / max(len(cycles), 1), "ip_ms": ip_ms, "ip_fps": 1e3 / ip_ms if ip_ms else None,
        "ps_model_ms": ps_ms, "system_ms": ip_ms + ps_ms, "system_fps": 1e3 / (ip_ms + ps_ms) if ip_ms else None,
        "ps_us_per_pass": ps_us_per_pass, "ps_ns_per_point": ps_ns_per_point,
    }


def stream_rate(frames: list[dict], k: int, clock_mhz: float = CLOCK_MHZ) -> dict | None:
    """Frame rate of a stream (pymodel.apps.stream records: ``n_points``, ``passes``, ``cycles``,
    ``cold``) from its cycles: the frames run on the RTL give theirs; every other frame's pass is
    N + 9 K + c cycles, c the largest pass overhead measured on those frames (the passes of one
    build differ only in N). The PS model adds :data:`PS_US_CONVERGE` per pass. None without a frame
    on the RTL (nothing measured to build on)."""
    measured = [f for f in frames if f["cycles"]]
    if not measured:
        return None
    offsets = sorted({int(c) - f["n_points"] - 9 * k for f in measured for c in f["cycles"]})
    c = offsets[-1]
    rows = []
    for f in frames:
        cyc = list(f["cycles"]) or [f["n_points"] + 9 * k + c] * f["passes"]
        rows.append(frame_time(cyc, f["n_points"], clock_mhz, PS_US_PER_PASS + PS_US_CONVERGE))

    def rate(sel):
        if not sel:
            return None
        ip = sum(r["ip_ms"] for r in sel)
        sys_ms = sum(r["system_ms"] for r in sel)
        return {"frames": len(sel), "ip_fps": 1e3 * len(sel) / ip, "system_fps": 1e3 * len(sel) / sys_ms,
                "ip_ms_mean": ip / len(sel), "system_ms_mean": sys_ms / len(sel),
                "passes_mean": float(np.mean([r["passes"] for r in sel]))}

    warm = [r for r, f in zip(rows, frames, strict=True) if not f["cold"]]
    return {"clock_mhz": clock_mhz, "pass_overhead_cycles": offsets, "frames_measured": len(measured),
            "cycles_rule": f"measured on {len(measured)} RTL frame(s); the others N + 9K + {c} per pass",
            "all": rate(rows), "warm": rate(warm), "per_frame": rows}


def _follow(path: Path, progress, stop: threading.Event) -> None:
    seen = 0
    while not stop.is_set():
        if path.exists():
            lines = path.read_text().splitlines()
            for _ in lines[seen:]:
                progress()
            seen = len(lines)
        stop.wait(0.2)


class PassChecker(threading.Thread):
    """The bit-exact check of a co-simulated frame, in the host process: follows the pass records
    tb/kmem_top/frame.py writes to the job folder (pymodel.hw.jobdir) and compares each with
    pymodel.core.ip.run_pass integer for integer while the simulator runs on. The first mismatch is
    kept (with pass, component and field) and sent back as the job's abort, which stops the frame at
    its next pass."""

    def __init__(self, job: JobDir, pr: spec.Preset):
        super().__init__(daemon=True)
        self.job, self.pr = job, pr
        self.done = threading.Event()  # the simulation has ended: check what is left, then stop
        self.checked = 0
        self.mismatches = 0
        self.error: str | None = None
        self.t_check = 0.0
        self.z = None

    def _check(self, i: int) -> None:
        alg, hw, got = self.job.read_pass(i)
        if self.z is None:
            self.z = self.job.read_points()
        t0 = time.perf_counter()
        want = ip.run_pass(self.pr, self.z, hw, alg)
        self.t_check += time.perf_counter() - t0
        self.checked += 1
        bad = want.mismatches(got)
        if bad:
            self.mismatches += len(bad)
            if self.error is None:
                more = f" and {len(bad) - 1} more" if len(bad) > 1 else ""
                self.error = (f"pass {i} ({alg}): RTL statistics differ from the model (model vs RTL) at "
                              f"{bad[0]}{more}")
                self.job.abort(f"stopped by the host's check: {self.error}")

    def run(self) -> None:
        i = 0
        while True:
            f = self.job.pass_path(i)
            if f.exists():
                try:
                    self._check(i)
                except Exception as e:  # a broken record must fail the frame, not just end this thread
                    self.error = f"pass {i}: the check could not run: {type(e).__name__}: {e}"
                    self.job.abort(f"stopped by the host's check: {self.error}")
                    return
                i += 1
            elif self.done.is_set() and not f.exists():  # (a record may land between the two looks)
                return
            else:
                self.done.wait(0.05)


def fit(points_m: np.ndarray, k: int, preset_name: str | None = None, km_iters: int = 10, em_iters: int = 25,
        tol: float | None = None, init: str = "interval", seed: int = 0, g_rule: str = "sigma1",
        sim: str = "verilator", k_max: int | None = None, data_width: int = DATA_WIDTH, check: bool = True,
        track_ll: bool = True, progress=None, work_dir: str | Path | None = None,
        corrupt_pass: int | None = None, start=None) -> RtlFit:
    """Algorithm 3 with every pass on the RTL. Raises RuntimeError if the simulation fails or a pass
    differs from the bit-exact model (the message names the pass, component and field; the check
    runs in this process while the simulator runs, see :class:`PassChecker`).
    ``corrupt_pass`` (tests of the checker only) flips one statistic the PS read back in that pass.
    ``start``: a warm start's map in metres (pymodel.core.fixed.fit's ``start``)."""
    pr = spec.preset(preset_name)
    if pr.is_float:
        raise ValueError("the float preset has no RTL")
    k_max = k_max or default_k_max(k, sim)
    if not 1 <= k <= k_max:
        raise ValueError(f"K = {k} does not fit a K_MAX = {k_max} build")
    if (slow := slow_sim_warning(sim, k_max)) is not None:
        warnings.warn(slow, RuntimeWarning, stacklevel=2)
    x = np.asarray(points_m, np.float64)
    with tempfile.TemporaryDirectory(prefix="game-cosim-", dir=work_dir) as tmp:
        job = JobDir(tmp)
        job.write_job({"k": k, "preset": pr.name, "km_iters": km_iters, "em_iters": em_iters, "tol": tol,
                       "init": init, "seed": seed, "g_rule": g_rule, "check": check, "track_ll": track_ll,
                       "corrupt_pass": corrupt_pass}, x, start)
        stop = threading.Event()
        follower = None
        if progress:
            follower = threading.Thread(target=_follow, args=(job.progress_path, progress, stop), daemon=True)
            follower.start()
        checker = PassChecker(job, pr)
        if check:
            checker.start()
        t0 = time.perf_counter()
        try:
            run_cocotb(sim=sim, toplevel="kmem_sys", test_module="frame", test_dir=TB_DIR,
                       parameters=build_parameters(pr.name, k_max, data_width, x.shape[0]),
                       sources=[HDL / "kmem_sys.v", HDL / "ddr_model.v", *rtl_sources("kmem_top")],
                       testcase="run_frame",
                       extra_env={JOB_ENV: str(job.root),
                                  "COCOTB_LOG_LEVEL": os.environ.get("COCOTB_LOG_LEVEL", "WARNING")},
                       build_tag="frame-",
                       verilator_args=VERILATOR_FAST)
        except AssertionError as e:
            if check:
                checker.done.set()
                checker.join()
            if checker.error:
                raise RuntimeError(f"co-simulation: {checker.error}") from None
            why = job.error() or f"{e} (see the log above)"
            raise RuntimeError(f"co-simulation failed after {job.passes_done()} pass(es): {why}") from None
        finally:
            stop.set()
            if follower:
                follower.join()
        t_sim = time.perf_counter() - t0
        if check:
            checker.done.set()
            checker.join()
            if checker.error:
                raise RuntimeError(f"co-simulation: {checker.error}")
        wall = time.perf_counter() - t0
        out, params = job.read_result()
    res = RtlFit(params=params, grid=Grid.from_dict(out["grid"]))
    res.algs, res.loglik, res.empty, res.dropped = out["algs"], out["loglik"], out["empty"], out["dropped"]
    res.change, res.stop = out["change"], out["stop"]
    res.extra.update(out["extra"])
    out["checked"] = check
    out["mismatches"] = checker.mismatches
    out["checked_passes"] = checker.checked
    if check and checker.checked != len(out["cycles"]):
        raise RuntimeError(f"co-simulation: {checker.checked} of {len(out['cycles'])} passes checked")
    out["wall_s"].update(total_incl_build=wall, model_check_host=checker.t_check, check_after_sim=wall - t_sim)
    out["sim"] = sim
    res.hw = out
    return res


def table3(points_m: np.ndarray, ks, preset_name: str = "exp5", sim: str = "verilator", k_max: int | None = None,
           clock_mhz: float = 250.0, km_iters: int = 10, em_iters: int = 25) -> dict:
    """Table III from the co-simulation: per K one K-means and one EM pass on ``points_m``, their cycles,
    ms per pass at ``clock_mhz`` and the frame rate of a (km_iters + em_iters)-pass frame, with the
    paper's figures (pymodel.paper) beside them. Returns {"rows", "table" (markdown), "notes"}."""
    from .. import paper

    rows, notes = [], []
    for k in ks:
        res = fit(points_m, k, preset_name, 1, 1, sim=sim, k_max=k_max)
        cyc = res.hw["cycles"]
        if len(set(cyc)) != 1:
            notes.append(f"K={k}: passes differ in length {cyc}")
        per_pass = max(cyc)
        frame = frame_time([per_pass] * (km_iters + em_iters), points_m.shape[0], clock_mhz)
        rows.append({"k": k, "n": int(points_m.shape[0]), "cycles_per_pass": per_pass,
                     "cycles_per_point": per_pass / points_m.shape[0], "ms_per_pass": per_pass / (clock_mhz * 1e3),
                     **frame, "mismatches": res.hw["mismatches"], "k_max": res.hw["k_max"]})
    h = paper.HEADLINE
    lines = [f"Table III from the co-simulation ({sim}, K_MAX = {rows[0]['k_max']}, N = {rows[0]['n']}, "
             f"{clock_mhz:g} MHz, {km_iters} K-means + {em_iters} EM passes)", "",
             "| K | cycles per pass | cycles per point | ms per pass | IP fps | system fps (PS model) "
             "| GAME (paper) ms per pass / fps |",
             "|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        lines.append(f"| {r['k']} | {r['cycles_per_pass']:,} | {r['cycles_per_point']:.3f} | {r['ms_per_pass']:.3f} "
                     f"| {r['ip_fps']:.1f} | {r['system_fps']:.1f} | {h['ms_per_pass']} / {h['fps']:g} |")
    lines += ["", paper.table3_note()]
    return {"rows": rows, "sim": sim, "table": "\n".join(lines), "notes": notes}
