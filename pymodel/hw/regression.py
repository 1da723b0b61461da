"""`make regression`: whole frames on the RTL over scenes x K x N x presets x seeds, each pass
checked bit-exact against pymodel.core.fixed, the final map against the float reference; and the TUM
odometry frames on the bit-exact model (sim "model"), which the RTL equals pass for pass.

Verilator runs the large cases on a K_MAX = 128 build (one per preset), Icarus the small ones on
small builds; two worker processes, each owning its builds, so no build folder is shared. Prints a
summary table and writes out/regression.json and out/regression.md; exits 1 if any case fails. Every
finished case is appended to out/regression.rows.jsonl at once, so a run stopped early keeps what it
measured (`--rescore out/regression.rows.jsonl` tabulates it, `--resume` runs only the rest).

The yardstick (docs/numerics.md sections 1 and 8): a preset with 8-bit points is compared with the
float reference run with the variance floor of its grid (fixed.yardstick_floor_m: an 8-bit grid
cannot resolve a surface thinner than its cell, float can); a 16-bit-point preset with plain float.
Both numbers are in the table. Tolerances on the final mean log-likelihood against the yardstick:
0.2 nat per point for Exp5 and 0.05 for Exp2 (the target is 0.1), 0.3 and 0.1 for maps of K <= 8
(so few components settle in different local optima on a 3 cm grid: -0.28 nat measured at 3K
points); on the separated blobs (Exp2) also the parameters: means within 2 cm, weights within 0.01,
variances within 5 %. The RTL equals the model bit for bit, so these are the model's accuracy.

Cases with a known gap between the model and float (KNOWN_GAPS, each with its reason) are run and
checked bit-exact like every other; their float comparison is printed as "known gap", counted
apart in the summary, and does not fail the run. Mismatches and simulation errors always do.
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .. import paths

LL_TOL = {"exp2": 0.05, "exp5": 0.2}
LL_TOL_COARSE = {"exp2": 0.1, "exp5": 0.3}  # K <= 8
# the fixed-point model itself (which the RTL equals bit for bit) is far from its yardstick on these
# (the grid and floor rules of spec version 2, docs/numerics.md sections 1, 2, 8, closed the TUM fr3
# frame's -55 nat at Exp5 and the PCL office scan's -1.14 at Exp2; the g cover of section 8 took the
# wide laser scan at Exp2 from -1.06 to -0.20, still outside Exp2's 0.05)
KNOWN_GAPS: dict[str, str] = {
    "pcl-room-scan-k128-exp2": "16-bit RStd on a 30 m laser scan: the live components' g at one sigma span 29 "
                               "bits, more than g's 16; since the cover of docs/numerics.md section 8 none rounds "
                               "to 0 (Exp2 from -1.06 to -0.20 nat, ahead of Exp5), but the heaviest saturate "
                               "near their centres",
}


def ll_tol(c: "Case") -> float:
    return LL_TOL_COARSE[c.preset] if c.k <= 8 else LL_TOL[c.preset]


def score(row: dict) -> dict:
    """ok / known gap / failed from a measured row and the tolerances above."""
    c = Case(**{k: row[k] for k in Case.__dataclass_fields__})
    if "error" in row:
        row.update(ok=False, verdict="FAILED")
        return row
    tol = ll_tol(c)
    in_tol = abs(row["d_loglik"]) <= tol
    if "params" in row:
        p = row["params"]
        in_tol = in_tol and p["d_mu_m"] < 0.02 and p["d_pi"] < 0.01 and p["d_var_rel"] < 0.05
    exact = row["mismatches"] == 0 and (row.get("checked", True) or row["sim"] == "model")
    gap = c.name in KNOWN_GAPS and not in_tol
    row.update(ll_tol=tol, ok=bool(exact and (in_tol or gap)),
               verdict="ok" if exact and in_tol else ("known gap" if exact and gap else "FAILED"))
    if gap:
        row["known_gap"] = KNOWN_GAPS[c.name]
    return row


@dataclass(frozen=True)
class Case:
    name: str
    scene: str
    n: int
    k: int
    preset: str
    sim: str
    seed: int = 0
    km_iters: int = 10
    em_iters: int = 25
    frame: int = -1  # scene "tum-odo": the index into the TUM odometry frames


def cases(quick: bool = False) -> list[Case]:

    big = [
        Case("room-90k-k128-exp5", "room", 90_000, 128, "exp5", "verilator"),
        Case("room-90k-k64-exp5-s1", "room", 90_000, 64, "exp5", "verilator", seed=1),
        Case("room-90k-k32-exp5-s2", "room", 90_000, 32, "exp5", "verilator", seed=2),
        Case("room-90k-k8-exp5", "room", 90_000, 8, "exp5", "verilator"),
        Case("room-90k-k128-exp2", "room", 90_000, 128, "exp2", "verilator"),
        Case("room-40k-k32-exp2-s3", "room", 40_000, 32, "exp2", "verilator", seed=3),
    ]
    if paths.shared_data_dir() is not None:
        big += [
            Case("bunny-k64-exp5", "bunny", 40_000, 64, "exp5", "verilator"),
            Case("tum-fr3-30k-k128-exp5", "tum-fr3", 30_000, 128, "exp5", "verilator"),
            Case("pcl-office-50k-k32-exp2", "pcl-office", 50_000, 32, "exp2", "verilator"),
            Case("pcl-office-50k-k32-exp5", "pcl-office", 50_000, 32, "exp5", "verilator"),
            Case("pcl-room-scan-k128-exp2", "pcl-room-scan", 120_000, 128, "exp2", "verilator"),
            Case("pcl-room-scan-k128-exp5", "pcl-room-scan", 120_000, 128, "exp5", "verilator"),
            Case("tum-odo-f07-k128-exp5", "tum-odo", 30_000, 128, "exp5", "verilator", frame=7),
        ]
        big += [Case(f"tum-odo-f{i:02d}-k128-exp5-model", "tum-odo", 30_000, 128, "exp5", "model", frame=i)
                for i in range(len(_tum_odometry_frames()))]
    small = [
        Case("room-3k-k8-exp5-icarus", "room", 3_000, 8, "exp5", "icarus"),
        Case("room-3k-k8-exp2-icarus-s4", "room", 3_000, 8, "exp2", "icarus", seed=4),
        Case("blobs-8k-k8-exp2-icarus", "blobs", 8_000, 8, "exp2", "icarus"),
    ]
    if quick:
        return [Case("room-5k-k8-exp5", "room", 5_000, 8, "exp5", "verilator", km_iters=2, em_iters=2),
                Case("room-2k-k4-exp2-icarus", "room", 2_000, 4, "exp2", "icarus", km_iters=2, em_iters=2)]
    return big + small


def _tum_odometry_frames():
    from ..apps import odometry, scenes

    return odometry.odometry_frames(paths.shared_data_dir() / scenes.TUM_FR3)


def points_of(c: Case) -> tuple[np.ndarray, object]:
    from ..apps import odometry, scenes

    if c.scene == "tum-odo":  # the odometry's own clouds (game odometry)
        root = paths.shared_data_dir() / scenes.TUM_FR3
        return odometry.frame_cloud(root, _tum_odometry_frames()[c.frame][1], c.n), None
    if c.scene == "blobs":
        b = scenes.blobs(k=c.k, n=c.n, seed=c.seed, shuffle=False, equal=True)  # one initial mean per blob
        return b.points, b
    return scenes.load_scene(c.scene, n_target=c.n, seed=c.seed), None


def run_case(c: Case) -> dict:
    from ..core import fixed, float_ref, spec
    from . import cosim

    t0 = time.perf_counter()
    pts, _ = points_of(c)
    row = {**asdict(c), "n_points": int(pts.shape[0]), "ok": False, "source_digest": source_digest()}
    try:
        if c.sim == "model":
            res = fixed.fit(pts, c.k, c.preset, c.km_iters, c.em_iters)
        else:
            res = cosim.fit(pts, c.k, c.preset, c.km_iters, c.em_iters, sim=c.sim)
    except (RuntimeError, AssertionError) as e:
        row.update(error=str(e)[:500], wall_s=time.perf_counter() - t0)
        return row
    pr = spec.preset(c.preset)
    f = float_ref.fit(pts, c.k, c.km_iters, c.em_iters)
    ff = float_ref.fit(pts, c.k, c.km_iters, c.em_iters, floor=fixed.yardstick_floor_m(pr, res.grid))
    yard = ff.loglik[-1] if pr.bw_z <= 8 else f.loglik[-1]
    row.update(passes=len(res.algs), loglik_rtl=res.loglik[-1], loglik_float=f.loglik[-1],
               loglik_float_floor=ff.loglik[-1], yardstick="float at the grid's floor" if pr.bw_z <= 8 else "float",
               d_loglik=res.loglik[-1] - yard, d_loglik_plain=res.loglik[-1] - f.loglik[-1],
               grid_fl=list(res.grid.fl), warnings=res.extra["warnings"])
    if c.sim == "model":
        row.update(cycles_per_pass=[], mismatches=0, checked=False, k_max=None)
    else:
        hw = res.hw
        row.update(cycles_per_pass=sorted(set(hw["cycles"])), mismatches=hw["mismatches"], checked=hw["checked"],
                   k_max=hw["k_max"], sim_wall_s=hw["wall_s"]["frame"])
    if c.scene == "blobs":
        of, ox = np.lexsort(f.params.mu.T), np.lexsort(res.params.mu.T)
        dmu = float(np.abs(res.params.mu[ox] - f.params.mu[of]).max())
        dpi = float(np.abs(res.params.pi[ox] - f.params.pi[of]).max())
        dvar = float((np.abs(res.params.var[ox] - f.params.var[of]) / f.params.var[of]).max())
        row.update(params={"d_mu_m": dmu, "d_pi": dpi, "d_var_rel": dvar})
    row.update(wall_s=time.perf_counter() - t0)
    return score(row)


ROWS_FILE = "regression.rows.jsonl"


def source_digest() -> str:
    """A digest of what a case's result depends on: the RTL, the testbench's PS and the model (rtl/, tb/,
    pymodel/core/, pymodel/hw/cosim.py). A row is kept by --resume only under the same digest, so a
    resumed table never mixes two versions of the RTL."""
    import hashlib

    h = hashlib.sha256()
    root = paths.REPO
    files = [*sorted((root / "rtl").rglob("*")), *sorted(p for p in (root / "tb").rglob("*.py")
                                                        if "sim_build" not in p.parts),
             *sorted((root / "tb" / "hdl").rglob("*.v")), *sorted((root / "pymodel" / "core").rglob("*.py")),
             root / "pymodel" / "hw" / "cosim.py"]
    for f in files:
        if f.is_file():
            h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def save_row(rows_path: Path, row: dict) -> None:
    """Append one finished case to the run's rows file (one JSON object a line), under a lock: the two
    workers share the file, and a run stopped before its table keeps every case it finished."""
    import fcntl
    import json

    from ..apps.io import json_safe

    line = json.dumps(json_safe(row)[0], allow_nan=False) + "\n"
    with open(rows_path, "a+b") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        end = f.seek(0, 2)
        if end:  # a line left unfinished by a killed run stays apart (load_rows skips it)
            f.seek(end - 1)
            if f.read(1) != b"\n":
                f.write(b"\n")
        f.write(line.encode())
        f.flush()
        fcntl.flock(f, fcntl.LOCK_UN)


def load_rows(rows_path: Path) -> list[dict]:
    """The cases a rows file holds (a line cut short by a killed run is ignored)."""
    import json

    rows = []
    if rows_path.is_file():
        for line in rows_path.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


# Rough wall seconds of a case on these machines, only to balance the two workers: the bit-exact model
# and the float reference dominate a Verilator case (per point and pass), an Icarus case is the
# simulation itself, a model case has no RTL; a group pays its build once. From `make regression`
# rows with the 2 cores shared: 90K points at K = 32, Verilator, ~400 s; the Icarus cases of issue
# 12's fourteenth round, 8K points at K = 8 in 320 s and 3K in 173-213 s; a model case of 30K
# points, ~220 s; the K_MAX = 128 Verilator build, 15-25 minutes loaded.
COST_PER_POINT_PASS = {"verilator": 1.3e-4, "icarus": 1.2e-3, "model": 2e-4}
COST_BUILD = {"verilator": 1500.0, "icarus": 60.0, "model": 0.0}


def group_cost(group: list[Case]) -> float:
    """Estimated seconds of a group of cases that share one build (see COST_PER_POINT_PASS)."""
    runs = sum(c.n * (c.km_iters + c.em_iters) * COST_PER_POINT_PASS[c.sim] for c in group)
    return runs + sum(COST_BUILD[s] for s in {c.sim for c in group})


def build_groups(todo: list[Case]) -> list[list[Case]]:
    """The cases by build (simulator, and the preset on Verilator): a group shares one build folder."""
    groups: dict[tuple, list[Case]] = {}
    for c in todo:
        groups.setdefault((c.sim, c.preset if c.sim == "verilator" else c.sim), []).append(c)
    return list(groups.values())


def split(todo: list[Case], workers: int = 2) -> list[list[Case]]:
    """The work of each worker: whole build groups (no build folder used twice at once), each to the
    worker with the least estimated work so far, the costliest group first."""
    parts: list[list[Case]] = [[] for _ in range(workers)]
    loads = [0.0] * workers
    for cost, g in sorted(((group_cost(g), g) for g in build_groups(todo)), key=lambda t: t[0], reverse=True):
        i = loads.index(min(loads))
        parts[i].extend(g)
        loads[i] += cost
    return parts


def run_group(group: list[Case], rows_path: Path | None = None) -> list[dict]:
    out = []
    for c in group:
        r = run_case(c)
        print(f"regression: {c.name}: {r['verdict']} ({r['wall_s']:.0f} s; cycles per pass {cycles_text(r)}; "
              f"{r.get('mismatches', '-')} mismatches)", flush=True)
        if rows_path is not None:
            save_row(rows_path, r)
        out.append(r)
    return out


def cycles_text(row: dict) -> str:
    """A case's distinct cycles per pass, as the table and the progress lines print them."""
    return "/".join(f"{c:,}" for c in row.get("cycles_per_pass", [])) or "—"


def table(rows: list[dict]) -> str:
    lines = ["| case | sim | N | K | grid fl | passes | cycles per pass | mismatches | LL fixed | LL float "
             "| LL float at floor | ΔLL vs yardstick (tol) | ΔLL vs float | wall s | |",
             "|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['name']} | {r['sim']} | {r['n_points']} | {r['k']} | | | | | | | | | | "
                         f"{r['wall_s']:.0f} | **FAILED**: {r['error'][:80]} |")
            continue
        cyc = cycles_text(r)
        mism = r["mismatches"] if r["sim"] != "model" else "—"
        star_f = "*" if r["yardstick"] == "float" else ""
        extra = ""
        if "params" in r:
            p = r["params"]
            extra = f" (μ {p['d_mu_m'] * 100:.2f} cm, π {p['d_pi']:.4f}, σ² {p['d_var_rel'] * 100:.1f} %)"
        fl = "(" + ", ".join(str(v) for v in r["grid_fl"]) + ")"
        lines.append(f"| {r['name']} | {r['sim']} | {r['n_points']:,} | {r['k']} | {fl} | {r['passes']} | {cyc} | "
                     f"{mism} | {r['loglik_rtl']:.4f} | {r['loglik_float']:.4f}{star_f} | "
                     f"{r['loglik_float_floor']:.4f}{'' if star_f else '*'} | "
                     f"{r['d_loglik']:+.4f} ({r['ll_tol']}) | {r['d_loglik_plain']:+.4f} | {r['wall_s']:.0f} | "
                     f"{r['verdict'] if r['verdict'] != 'FAILED' else '**FAILED**'}{extra} |")
    lines += ["", "\\* the yardstick: float at the grid's variance floor for 8-bit points, plain float for 16-bit "
              "points (docs/numerics.md section 8). LL fixed is the RTL's map (sim verilator/icarus, every pass "
              "checked) or the model's (sim model)."]
    gaps = [r for r in rows if r.get("known_gap")]
    if gaps:
        lines += ["", "Known gaps (bit-exact to the model; the model is off float here):"]
        lines += [f"- {r['name']}: {r['known_gap']}" for r in gaps]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pymodel.hw.regression", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two small cases (a smoke test of the harness)")
    ap.add_argument("--only", help="run only cases whose name contains this")
    ap.add_argument("--out-dir", default="out")
    ap.add_argument("--rescore", metavar="JSON",
                    help="re-apply the tolerances to a saved run's measurements (regression.json, or the rows "
                         f"file {ROWS_FILE} of a run that stopped early)")
    ap.add_argument("--resume", action="store_true",
                    help=f"keep the cases OUT_DIR/{ROWS_FILE} already holds (an earlier run that stopped) and "
                         "run only the others; the table covers both")
    a = ap.parse_args(argv)
    out = Path(a.out_dir)
    if a.rescore:
        import json
        import re

        if a.rescore.endswith(".jsonl"):
            saved_rows = load_rows(Path(a.rescore))
            return report([score(r) for r in saved_rows], sum(r["wall_s"] for r in saved_rows), out)
        saved = json.loads(Path(a.rescore).read_text())
        wall = saved.get("wall_s") or float(re.search(r"(\d+) s$", saved["summary"]).group(1))
        return report([score(r) for r in saved["rows"]], wall, out)
    out.mkdir(parents=True, exist_ok=True)
    rows_path = out / ROWS_FILE
    wanted = [c for c in cases(a.quick) if not a.only or a.only in c.name]
    names = {c.name for c in wanted}
    digest = source_digest()
    kept = [r for r in load_rows(rows_path) if r["name"] in names] if a.resume else []
    stale = sorted(r["name"] for r in kept if r.get("source_digest") != digest)
    if stale:
        print(f"regression: not kept (measured on other sources than these, {digest}): {', '.join(stale)}",
              flush=True)
        kept = [r for r in kept if r["name"] not in stale]
    if not a.resume:
        rows_path.unlink(missing_ok=True)
    done = {r["name"] for r in kept}
    todo = [c for c in wanted if c.name not in done]
    if kept:
        print(f"regression: {len(kept)} case(s) kept from {rows_path}: {', '.join(sorted(done))}", flush=True)
    t0 = time.perf_counter()
    parts = [h for h in split(todo) if h]
    with ProcessPoolExecutor(max_workers=2) as ex:
        rows = [r for part in ex.map(run_group, parts, [rows_path] * len(parts)) for r in part]
    rows = [score(r) for r in kept] + rows
    order = {c.name: i for i, c in enumerate(wanted)}
    rows.sort(key=lambda r: order[r["name"]])
    return report(rows, time.perf_counter() - t0 + sum(r["wall_s"] for r in kept), out)


def report(rows: list[dict], wall: float, out: Path) -> int:
    from ..apps.io import write_json

    text = table(rows)
    failed = [r["name"] for r in rows if not r["ok"]]
    gaps = [r["name"] for r in rows if r.get("known_gap")]
    summary = (f"{len(rows)} cases: {len(rows) - len(failed) - len(gaps)} ok, {len(gaps)} known gap(s), "
               f"{len(failed)} failed; {sum(r.get('mismatches', 0) for r in rows)} mismatching statistics; "
               f"{wall:.0f} s")
    print(text)
    print(summary)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "regression.json", {"rows": rows, "summary": summary, "wall_s": wall})
    (out / "regression.md").write_text(text + "\n\n" + summary + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
