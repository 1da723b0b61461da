"""The co-simulation's job folder: the one definition of what the host (pymodel.hw.cosim) and the
PS program in the simulator (tb/kmem_top/frame.py) exchange, and how each file is written and read.

    job.json        host -> PS   the frame's settings (K, preset, schedule, check, ...)
    points.npy      host -> PS   the cloud in metres (N, 3)
    start.npz       host -> PS   a warm start's map in metres (pi, mu, var), when the frame has one
    z.npy           PS -> host   the quantised points, once per frame (for the check)
    passes/NNNN.npz PS -> host   one pass: the parameter codes and settings it ran with, its statistics
    abort.txt       host -> PS   the host's check found a mismatch: the next pass stops the frame
    progress.txt    PS -> host   one line per pass: index, algorithm, cycles
    error.txt       PS -> host   why the frame failed
    result.json     PS -> host   the frame's record (passes, cycles, grid, wall times, ...)
    map.npz         PS -> host   the map in metres (pi, mu, var)

Files another process waits for (pass records) are written beside their name and renamed, so a
reader never sees half a file. Nothing else in the project names these files.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core import ip
from ..core.update import Params

JOB, POINTS, START, Z, PASSES, ABORT, PROGRESS, ERROR, RESULT, MAP = (
    "job.json", "points.npy", "start.npz", "z.npy", "passes", "abort.txt", "progress.txt", "error.txt", "result.json",
    "map.npz")
ENV = "GAME_JOB"  # the environment variable that gives the PS program its job folder


class JobDir:
    """One frame's job folder (``root``)."""

    def __init__(self, root: str | Path):
        self.root = Path(root)

    # -------------------------------------------------------------- host -> PS
    def write_job(self, settings: dict, points_m: np.ndarray, start: Params | None = None) -> None:
        np.save(self.root / POINTS, np.asarray(points_m, np.float64))
        if start is not None:
            np.savez(self.root / START, pi=start.pi, mu=start.mu, var=start.var)
        (self.root / JOB).write_text(json.dumps(settings))

    def read_job(self) -> tuple[dict, np.ndarray]:
        return json.loads((self.root / JOB).read_text()), np.load(self.root / POINTS)

    def read_start(self) -> Params | None:
        f = self.root / START
        if not f.exists():
            return None
        m = np.load(f)
        return Params(pi=m["pi"], mu=m["mu"], var=m["var"])

    def abort(self, why: str) -> None:
        (self.root / ABORT).write_text(why)

    def abort_reason(self) -> str | None:
        f = self.root / ABORT
        return f.read_text() if f.exists() else None

    # -------------------------------------------------------------- PS -> host
    def write_points(self, z: np.ndarray) -> None:
        np.save(self.root / Z, np.asarray(z, np.int64))

    def read_points(self) -> np.ndarray:
        return np.load(self.root / Z)

    def pass_path(self, i: int) -> Path:
        return self.root / PASSES / f"{i:04d}.npz"

    def write_pass(self, i: int, alg: str, hw: ip.FixedParams, st: ip.Stats) -> None:
        """One pass's record; renamed into place, so the host sees whole files only."""
        final = self.pass_path(i)
        final.parent.mkdir(exist_ok=True)
        tmp = final.with_name(f".{final.name}")
        with tmp.open("wb") as f:
            np.savez(f, alg=alg, mu=hw.mu, rstd=hw.rstd, w=hw.w, g_frac=-1 if hw.g_frac is None else hw.g_frac,
                     a_shift=-1 if hw.a_shift is None else hw.a_shift, km_shift=np.asarray(hw.km_shift),
                     eta=st.eta, rho=st.rho, tau=st.tau, dropped=st.dropped, points=st.points)
        tmp.rename(final)

    def read_pass(self, i: int) -> tuple[str, ip.FixedParams, ip.Stats]:
        r = np.load(self.pass_path(i))
        g_frac, a_sh = int(r["g_frac"]), int(r["a_shift"])
        hw = ip.FixedParams(mu=r["mu"], rstd=r["rstd"], w=r["w"], g_frac=None if g_frac < 0 else g_frac,
                               a_shift=None if a_sh < 0 else a_sh, km_shift=tuple(int(v) for v in r["km_shift"]))
        st = ip.Stats(eta=r["eta"], rho=r["rho"], tau=r["tau"], dropped=int(r["dropped"]), points=int(r["points"]))
        return str(r["alg"]), hw, st

    def log_progress(self, i: int, alg: str, cycles: int) -> None:
        with (self.root / PROGRESS).open("a") as f:
            f.write(f"{i} {alg} {cycles}\n")

    @property
    def progress_path(self) -> Path:
        return self.root / PROGRESS

    def passes_done(self) -> int:
        p = self.root / PROGRESS
        return len(p.read_text().splitlines()) if p.exists() else 0

    def write_error(self, why: str) -> None:
        (self.root / ERROR).write_text(why)

    def error(self) -> str | None:
        f = self.root / ERROR
        return f.read_text() if f.exists() else None

    def write_result(self, record: dict, params: Params) -> None:
        np.savez(self.root / MAP, pi=params.pi, mu=params.mu, var=params.var)
        (self.root / RESULT).write_text(json.dumps(record, indent=1))

    def read_result(self) -> tuple[dict, Params]:
        m = np.load(self.root / MAP)
        return json.loads((self.root / RESULT).read_text()), Params(pi=m["pi"], mu=m["mu"], var=m["var"])
