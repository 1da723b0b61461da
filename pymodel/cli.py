"""The `game` command: fit maps, inspect the numeric spec, calibrate, benchmark."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from . import regmap, spec
from .io import InputError, write_json


def _positive_int(s: str) -> int:
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {s!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0: {v}")
    return v


def load_input(args) -> np.ndarray:
    from . import io, scenes

    if args.max_depth is not None and not (args.max_depth > 0 and np.isfinite(args.max_depth)):
        raise InputError(f"--max-depth must be a positive depth in metres, got {args.max_depth}")
    if args.scene:
        pts = scenes.load_scene(args.scene, n_target=args.n, seed=args.seed, max_depth=args.max_depth)
    else:
        path = Path(args.input)
        if path.suffix.lower() == ".png":
            if not args.camera:
                raise InputError(f"{path}: a depth PNG needs --camera camera.txt (fx fy cx cy depth_scale)")
            cam = io.read_tum_camera(args.camera)
            pts = io.depth_to_cloud(path, cam["fx"], cam["fy"], cam["cx"], cam["cy"], cam["depth_scale"],
                                    args.max_depth)
        else:
            if args.max_depth is not None:
                raise InputError("--max-depth applies to depth images (.png with --camera), not to point clouds")
            pts = io.load_cloud(path, drop_invalid=args.drop_invalid)
        if args.n:
            pts = io.voxel_downsample_to(pts, args.n)
    return io.check_points(pts)


def validate_fit(args, n_points: int) -> None:
    kmax = spec.k_max()
    if not 1 <= args.k <= kmax:
        raise InputError(f"K must be in 1..{kmax}, got {args.k}")
    if n_points > spec.n_max():
        raise InputError(f"N = {n_points} exceeds the supported maximum {spec.n_max()} (use --n to filter)")
    if args.k > n_points:
        raise InputError(f"K = {args.k} exceeds the number of points N = {n_points}")
    if args.km_iters + args.em_iters == 0:
        raise InputError("nothing to do: --km-iters and --em-iters are both 0")
    if args.var_floor is not None:
        if not (args.var_floor > 0 and np.isfinite(args.var_floor)):
            raise InputError(f"--var-floor must be a positive variance in m^2, got {args.var_floor}")
        if args.backend == "rtl":
            raise InputError("--var-floor applies to the float and fixed backends (the RTL's PS uses the grid's floor)")
    pr = spec.preset(args.preset)
    if args.backend in ("fixed", "rtl") and pr.is_float:
        raise InputError(f"preset {pr.name} is the float preset; use --backend float")
    if args.backend == "rtl" and args.k_max is not None and not args.k <= args.k_max <= kmax:
        raise InputError(f"--k-max must be in K..{kmax} (K = {args.k}), got {args.k_max}")


def cmd_fit(args) -> int:
    from tqdm import tqdm

    from . import fixed, float_ref, io
    from .plot import plot_map

    pts = load_input(args)
    validate_fit(args, pts.shape[0])
    total = args.km_iters + args.em_iters
    bar = tqdm(total=total, desc=f"{args.backend} K={args.k} N={pts.shape[0]}", unit="pass",
               disable=args.quiet or None)
    t0 = time.perf_counter()
    if args.backend == "float":
        res = float_ref.fit(pts, args.k, args.km_iters, args.em_iters, tol=args.tol, init=args.init,
                            seed=args.seed, progress=bar.update, floor=args.var_floor or 0.0)
        preset_name = "exp1"
        extra = {"var_floor_m2": [args.var_floor or 0.0] * 3, "warnings": []}
    else:
        if args.backend == "rtl":
            from . import cosim

            try:
                res = cosim.fit(pts, args.k, args.preset, args.km_iters, args.em_iters, tol=args.tol,
                                init=args.init, seed=args.seed, sim=args.sim, k_max=args.k_max,
                                progress=bar.update)
            except RuntimeError as exc:
                bar.close()
                print(f"game: {exc}", file=sys.stderr)
                return 1
        else:
            res = fixed.fit(pts, args.k, args.preset, args.km_iters, args.em_iters, tol=args.tol,
                            init=args.init, seed=args.seed, progress=bar.update, var_floor=args.var_floor)
        preset_name = spec.preset(args.preset).name
        extra = {"grid": res.grid.as_dict(), "z_saturated": res.extra["z_saturated"],
                 "grid_health": res.extra["grid_health"], "var_floor_m2": res.extra["var_floor_m2"],
                 "warnings": res.extra["warnings"]}
        if args.backend == "rtl":
            extra["rtl"] = rtl_report(res.hw, args.clock_mhz)
    wall = time.perf_counter() - t0
    bar.close()
    report = {
        "backend": args.backend,
        "preset": preset_name,
        "input": args.scene and f"scene:{args.scene}" or str(args.input),
        "n_points": int(pts.shape[0]),
        "k": args.k,
        "passes": {"km": res.algs.count("km"), "em": res.algs.count("em")},
        "algs": res.algs,
        "loglik": res.loglik,
        "final_loglik": res.loglik[-1],
        "dropped_points": res.dropped,
        "empty_components": res.empty,
        "live_components": int((res.params.pi > 0).sum()),
        "reg_covar_m2": float_ref.REG_COVAR,
        "wall_s": round(wall, 3),
        **extra,
    }
    for w in report["warnings"]:
        print(f"game: warning: {w}", file=sys.stderr)
    if args.strict and report["warnings"]:
        print(f"game: error: --strict: {len(report['warnings'])} warning(s); no output written", file=sys.stderr)
        return 2
    if args.out:
        io.write_gmm(args.out, res.params)
    if args.report:
        io.write_json(args.report, report)
    if args.plot:
        plot_map(args.plot, pts, res.params,
                 title=f"{report['input']}: {args.backend} {preset_name}, K={args.k}, N={pts.shape[0]}")
    if not args.quiet and args.backend == "rtl":
        print_rtl(report["rtl"])
    if not args.quiet:
        print(f"{args.backend}/{preset_name}: N={pts.shape[0]} K={args.k} passes km={report['passes']['km']} "
              f"em={report['passes']['em']} loglik={report['final_loglik']:.4f} "
              f"dropped(last)={res.dropped[-1]} live={report['live_components']} wall={wall:.1f}s")
        written = [f for f in (args.out, args.report, args.plot) if f]
        if written:
            print("wrote " + ", ".join(written))
    return 0


def rtl_report(hw: dict, clock_mhz: float) -> dict:
    """The co-simulation's part of a fit report: cycles, fps, the bit-exact check, wall times."""
    from . import cosim

    return {
        "sim": hw["sim"], "k_max": hw["k_max"], "data_width": hw["data_width"],
        "cycles_per_pass": hw["cycles"], "cycles_total": int(sum(hw["cycles"])),
        "bit_exact": {"checked_passes": len(hw["cycles"]) if hw["checked"] else 0,
                      "mismatches": hw["mismatches"]},
        "fps": cosim.frame_time(hw["cycles"], hw["n"], clock_mhz),
        "wall_s": {k: round(v, 3) if isinstance(v, float) else v for k, v in hw["wall_s"].items()},
    }


def print_rtl(r: dict) -> None:
    cyc = r["cycles_per_pass"]
    print(f"rtl ({r['sim']}, K_MAX={r['k_max']}, {r['data_width']}-bit AXI): cycles per pass " +
          " ".join(str(c) for c in cyc))
    f = r["fps"]
    chk = r["bit_exact"]
    print(f"  bit-exact vs pymodel.fixed: {chk['checked_passes']} passes checked, {chk['mismatches']} mismatches")
    print(f"  total {f['cycles_total']} cycles = {f['ip_ms']:.3f} ms at {f['clock_mhz']:g} MHz "
          f"({f['ms_per_pass_mean']:.3f} ms per pass): {f['ip_fps']:.1f} fps for the IP alone; "
          f"{f['system_fps']:.1f} fps with the PS model ({f['ps_us_per_pass']:g} us per pass + "
          f"{f['ps_ns_per_point']:g} ns per point, docs/cosim.md)")


def cmd_fps(args) -> int:
    from . import cosim, scenes

    pts = scenes.load_scene(args.scene, n_target=args.n, seed=args.seed)
    rows = []
    for k in args.ks:
        res = cosim.fit(pts, k, args.preset, 1, 1, sim=args.sim, k_max=args.k_max)
        cyc = res.hw["cycles"]
        if len(set(cyc)) != 1:
            print(f"game fps: note: K={k}: passes differ in length {cyc}", file=sys.stderr)
        per_pass = max(cyc)
        frame = cosim.frame_time([per_pass] * (args.km_iters + args.em_iters), pts.shape[0], args.clock_mhz)
        rows.append({"k": k, "n": int(pts.shape[0]), "cycles_per_pass": per_pass,
                     "cycles_per_point": per_pass / pts.shape[0],
                     "ms_per_pass": per_pass / (args.clock_mhz * 1e3), **frame,
                     "mismatches": res.hw["mismatches"], "k_max": res.hw["k_max"]})
    lines = [f"Table III from the co-simulation ({args.sim}, K_MAX = {rows[0]['k_max']}, N = {rows[0]['n']}, "
             f"{args.clock_mhz:g} MHz, {args.km_iters} K-means + {args.em_iters} EM passes)", "",
             "| K | cycles per pass | cycles per point | ms per pass | IP fps | system fps (PS model) "
             "| GAME (paper) ms per pass / fps |",
             "|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        lines.append(f"| {r['k']} | {r['cycles_per_pass']:,} | {r['cycles_per_point']:.3f} | {r['ms_per_pass']:.3f} "
                     f"| {r['ip_fps']:.1f} | {r['system_fps']:.1f} | 0.48 / 59 |")
    lines += ["", "Paper, K = 128, one EM pass: 1080Ti 39.2 ms, TX2 273.7 ms (GAME 0.48 ms)."]
    text = "\n".join(lines)
    print(text)
    if args.out:
        from . import io

        io.write_json(args.out, {"rows": rows, "sim": args.sim, "table": text})
    return 0


def cmd_spec(args) -> int:
    if args.verilog:
        sys.stdout.write(spec.verilog_header(args.verilog))
    elif args.phi_hex:
        sys.stdout.write(spec.phi_lut_hex(args.phi_hex))
    elif args.phi_vh:
        sys.stdout.write(spec.phi_lut_verilog())
    elif args.regs_vh:
        sys.stdout.write(regmap.verilog_header())
    elif args.regs_md:
        print(regmap.markdown())
    elif args.json:
        print(json.dumps(spec.preset(args.json).as_dict(), indent=2))
    elif args.check_docs:
        text = Path(args.check_docs).read_text()
        table = spec.markdown_table()
        if table not in text:
            print(f"{args.check_docs}: the derived-format table is out of date; paste `game spec --markdown`",
                  file=sys.stderr)
            return 1
        print(f"{args.check_docs}: derived-format table matches spec.json")
    else:
        print(spec.markdown_table())
    return 0


def cmd_calibrate(args) -> int:
    from . import calibrate, fixed, scenes

    pts = scenes.load_scene(args.scene, n_target=args.n, seed=args.seed, max_depth=args.max_depth)
    names = [args.preset] if args.preset else spec.fixed_preset_names()
    rows = []
    for name in names:
        if args.grid:
            r = calibrate.study_grid(pts, args.k, name, em_iters=args.em_iters)
            print(f"{args.scene} N={pts.shape[0]} K={args.k} {name}: final loglik - float / - float at the "
                  "grid's floor (" + ", ".join(f"{g} fl={tuple(r[g]['fl'])} sat={r[g]['saturated']} "
                                               f"{r[g]['dloglik']:+.3f} / {r[g]['d_floor']:+.3f}"
                                               for g in calibrate.GRIDS) + ")", flush=True)
        elif args.floor:
            r = calibrate.study_floor(pts, args.k, name, em_iters=args.em_iters)
            print(f"{args.scene} N={pts.shape[0]} K={args.k} {name}: final loglik - float / - float at the "
                  "grid's floor (" + ", ".join(f"{f} {r[f]['dloglik']:+.3f} / {r[f]['d_floor']:+.3f}"
                                               for f in fixed.FLOOR_RULES) + ")", flush=True)
        elif args.rstd:
            frs = args.f_rstd or [spec.preset(name).f_rstd]
            r = calibrate.study_rstd(pts, args.k, name, frs, em_iters=args.em_iters)
            for row in r["rows"]:
                print(f"{args.scene} N={pts.shape[0]} K={args.k} {name} f_rstd={row['f_rstd']}"
                      f"{' (spec)' if row['f_rstd'] == r['spec_f_rstd'] else ''} sigma_min="
                      f"{row['sigma_min_units']:.3g} units, A shift {row['a_rule']}: final loglik - float "
                      f"{row['dloglik']:+.3f}, dropped {row['dropped']}", flush=True)
        elif args.rules:
            r = calibrate.study_g_rules(pts, args.k, name, em_iters=args.em_iters)
            print(f"{args.scene} N={pts.shape[0]} K={args.k} {name}: final loglik - float ("
                  + ", ".join(f"{rule} {r[rule]['dloglik']:+.3f}" for rule in calibrate.RULES) + ")",
                  flush=True)
        else:
            r = calibrate.calibrate_g(pts, args.k, name, em_iters=args.em_iters)
            print(f"{name}: g_frac by Eq. 10 = {r['g_frac_eq10']} (spec: {r['g_frac_spec']}), "
                  f"{r['values']} values, median g {r['g_median']:.3g}, max {r['g_max']:.3g}", flush=True)
        rows.append(r)
    if args.out:
        write_json(args.out, rows)
    return 0


def cmd_register(args) -> int:
    from . import register

    src, tgt = register.Mixture.from_file(args.source), register.Mixture.from_file(args.target)
    init = register.read_transform(args.init) if args.init else None
    r = register.register(src, tgt, init=init, isoplanar=not args.no_isoplanar)
    np.savetxt(sys.stdout, r.T, fmt="%.9f")
    print(f"score {r.score:.6f}  iterations {r.iterations}  {'converged' if r.success else 'NOT converged'}")
    if args.out:
        from .io import atomic_write

        atomic_write(args.out, "\n".join(" ".join(f"{v:.9f}" for v in row) for row in r.T) + "\n")
    return 0 if r.success else 1


def cmd_table1(args) -> int:
    from . import experiments as ex
    from . import scenes
    from .io import InputError, load_cloud, voxel_downsample_to

    root = scenes.shared_data_dir()
    if root is None:
        raise InputError("game table1 needs the Stanford Bunny in ../shared/data (or $GAME_SHARED_DATA)")
    bunny = root / "stanford_bunny"
    pts = load_cloud(bunny / "reconstruction" / "bun_zipper.ply")
    trials, k, km, em, pair_trials = args.trials, args.k, args.km_iters, args.em_iters, args.pair_trials
    if args.quick:
        pts = voxel_downsample_to(pts, 4000)
        trials, k, km, em, pair_trials = min(trials, 2), min(k, 16), 3, 5, 1
    presets = args.presets.split(",") if args.presets else spec.preset_names()
    for p in presets:
        spec.preset(p)
    out = Path(args.out_dir)
    errs = ex.table1(pts, k, trials, presets, args.seed, km, em, processes=args.jobs)
    summ = ex.summarise(errs)
    title = f"Table I: bunny N={pts.shape[0]} K={k}, {trials} trials (+-15 deg, +-5 cm), seed {args.seed}"
    text = ex.markdown(summ, title)
    pair = ex.paired(errs)
    if pair:
        text += "\n\n" + ex.markdown_paired(pair, f"Paired: each preset's error minus float's on the same "
                                                     f"{trials} moved clouds")
    res = {"protocol": {"n_points": int(pts.shape[0]), "k": k, "trials": trials, "seed": args.seed,
                        "km_iters": km, "em_iters": em}, "summary": summ, "paired": pair, "errors": errs}
    if pair_trials:
        pair_root = bunny if (bunny / "data" / "bun045.ply").exists() else None
        if pair_root is not None:
            perrs = ex.scan_pair_errors(pair_root, k, presets, pair_trials, args.seed + 1, km, em)
            psum = ex.summarise(perrs)
            text += "\n\n" + ex.markdown(psum, f"Real scans bun045 -> bun000 (partial overlap), K={k}, "
                                          f"{pair_trials} starts at the ground truth perturbed by up to "
                                          f"+-{ex.PAIR_PERTURB[0]:g} deg, +-{ex.PAIR_PERTURB[1] * 100:g} cm")
            res["scan_pair"] = {"summary": psum, "errors": perrs}
    print(text)
    write_json(out / "table1.json", res)
    ex.plot_errors(out / "table1.png", errs, title)
    (out / "table1.md").write_text(text + "\n")
    print(f"wrote {out / 'table1.json'}, {out / 'table1.md'}, {out / 'table1.png'}")
    return 0


def cmd_odometry(args) -> int:
    from . import odometry, scenes

    root = scenes.shared_data_dir()
    tum = root / scenes.TUM_FR3 if root else None
    if tum is None or not (tum / "groundtruth.txt").exists():
        raise InputError("game odometry needs TUM fr3/long_office_household in ../shared/data")
    n, k, frames, km, em = args.n, args.k, args.frames, args.km_iters, args.em_iters
    if args.quick:
        n, k, frames, km, em = 3000, 16, 3, 3, 5
    runs, gt, ts = odometry.run(tum, n, k, frames, km_iters=km, em_iters=em, seed=args.seed)
    title = f"TUM fr3/long_office_household: {len(gt)} frames, N~{n} per frame, K={k}"
    text = odometry.markdown(runs, title)
    print(text)
    out = Path(args.out_dir)
    write_json(out / "odometry.json", {"protocol": {"n_points": n, "k": k, "frames": len(gt), "km_iters": km,
                                                      "em_iters": em, "seed": args.seed, "timestamps": ts},
                                         "groundtruth_xyz": gt,
                                         "runs": {lab: r.__dict__ for lab, r in runs.items()}})
    odometry.plot(out / "odometry.png", runs, gt, title)
    (out / "odometry.md").write_text(text + "\n")
    print(f"wrote {out / 'odometry.json'}, {out / 'odometry.md'}, {out / 'odometry.png'}")
    return 0


def cmd_navigate(args) -> int:
    from . import navigate as nv

    presets = args.presets.split(",")
    for p in presets:
        spec.preset(p)
    n, k, km, em = args.n, args.k, args.km_iters, args.em_iters
    if args.quick:
        n, k, km, em = 6000, 24, 5, 8
    pts, maps, paths = nv.run(presets, k, n, args.seed, km, em, scene=args.scene)
    title = f"GMM navigation, scene {args.scene}: {n} points, K={k}, maps {', '.join(presets)}"
    text = nv.markdown(paths, title)
    print(text)
    out = Path(args.out_dir)
    stem = "navigate" if args.scene == "boxes" else f"navigate-{args.scene}"
    write_json(out / f"{stem}.json", {
        "protocol": {"scene": args.scene, "n_points": n, "k": k, "km_iters": km, "em_iters": em, "seed": args.seed,
                     "start": nv.START, "goal": nv.GOAL, "beta": nv.BETA, "robot_radius": nv.ROBOT_RADIUS},
        "paths": {p: {"success": r.success, "reached": r.reached, "length_m": r.length, "clearance_m": r.clearance,
                      "xy": r.xy.tolist()} for p, r in paths.items()}})
    nv.plot(out / f"{stem}.png", pts, maps, paths, title, scene=args.scene)
    (out / f"{stem}.md").write_text(text + "\n")
    print(f"wrote {out / f'{stem}.json'}, {out / f'{stem}.md'}, {out / f'{stem}.png'}")
    return 0


def cmd_bench(args) -> int:
    from .bench import run_bench

    return run_bench(args)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="game", description="GAME: GMM mapping engine (models, PS, tools)")
    sub = ap.add_subparsers(dest="cmd", required=True)

    f = sub.add_parser("fit", help="build a GMM map from a point cloud or a named scene")
    src = f.add_mutually_exclusive_group(required=True)
    src.add_argument("input", nargs="?", help="point cloud (.ply .pcd .xyz .pts) or TUM depth .png")
    src.add_argument("--scene", help="named scene: room, blobs, bunny, tum-fr3, pcl-office")
    f.add_argument("--k", type=int, required=True, help="number of components (1..128)")
    f.add_argument("--n", type=_positive_int, default=None, help="voxel-filter to about N points")
    f.add_argument("--backend", choices=["float", "fixed", "rtl"], default="fixed",
                   help="float reference, bit-exact model, or the RTL in co-simulation")
    f.add_argument("--sim", choices=["verilator", "icarus"], default="verilator", help="simulator (--backend rtl)")
    f.add_argument("--k-max", type=int, default=None,
                   help="K_MAX of the RTL build (--backend rtl; default 128 on Verilator, next power of 2 on Icarus)")
    f.add_argument("--clock-mhz", type=float, default=250.0, help="clock for the fps estimate (--backend rtl)")
    f.add_argument("--preset", default=None, help="fixed-point preset exp2..exp6 (default exp5)")
    f.add_argument("--km-iters", type=_positive_int, default=10)
    f.add_argument("--em-iters", type=_positive_int, default=25)
    f.add_argument("--tol", type=float, default=None, help="stop EM when mean log-likelihood changes < TOL")
    f.add_argument("--var-floor", type=float, default=None, metavar="M2",
                   help="a variance floor of UpdateParam in m^2, on top of reg_covar (1e-6, added) and, for "
                        "fixed, the grid's own floor (docs/numerics.md section 8); float and fixed backends")
    f.add_argument("--max-depth", type=float, default=None, metavar="M",
                   help="depth images: drop pixels farther than M metres (off unless given)")
    f.add_argument("--strict", action="store_true",
                   help="treat a grid warning (crowded cells, dropped points) as an error: exit 2, no output")
    f.add_argument("--init", choices=["interval", "random"], default="interval",
                   help="initial means: equal intervals (Alg. 3) or random points (--seed)")
    f.add_argument("--camera", help="intrinsics file for a depth PNG (TUM camera.txt format)")
    f.add_argument("--drop-invalid", action="store_true", help="drop NaN/inf points instead of failing")
    f.add_argument("--seed", type=int, default=0, help="seed of synthetic scenes and of --init random")
    f.add_argument("--out", help="map file (.gmm, CSV); without it no map is written")
    f.add_argument("--report", help="JSON report")
    f.add_argument("--plot", help="PNG plot")
    f.add_argument("--quiet", action="store_true")
    f.set_defaults(func=cmd_fit)

    s = sub.add_parser("spec", help="print the numeric spec (derived table, Verilog params, phi LUT)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--markdown", action="store_true", help="derived-format table (default)")
    g.add_argument("--verilog", metavar="PRESET", help="Verilog localparams of a preset")
    g.add_argument("--phi-hex", metavar="PRESET", help="$readmemh image of the phi LUT")
    g.add_argument("--phi-vh", action="store_true", help="the phi ROM contents (rtl/phi_lut.vh)")
    g.add_argument("--regs-vh", action="store_true", help="register map localparams (rtl/kmem_regs.vh)")
    g.add_argument("--regs-md", action="store_true", help="register map table (docs/registers.md)")
    g.add_argument("--json", metavar="PRESET", help="all fields of a preset as JSON")
    g.add_argument("--check-docs", metavar="FILE", help="fail if FILE lacks the current table")
    s.set_defaults(func=cmd_spec)

    c = sub.add_parser("calibrate", help="Eq. 10 choice of g's fractional length on a scene")
    c.add_argument("--scene", default="room")
    c.add_argument("--n", type=_positive_int, default=90_000)
    c.add_argument("--k", type=int, default=128)
    c.add_argument("--preset", default=None)
    c.add_argument("--em-iters", type=_positive_int, default=25)
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--max-depth", type=float, default=None, help="depth-image scenes: cut at this depth (m)")
    cg = c.add_mutually_exclusive_group()
    cg.add_argument("--rules", action="store_true", help="compare the per-pass g_frac rules instead")
    cg.add_argument("--floor", action="store_true",
                    help="compare UpdateParam's variance floors (RStd's, one cell's noise, none) instead")
    cg.add_argument("--rstd", action="store_true",
                    help="compare RStd fractions (--f-rstd) with the A_SHIFT rule and a fixed A shift instead")
    c.add_argument("--f-rstd", type=lambda s: [int(v) for v in s.split(",")], default=None,
                   help="RStd fractions for --rstd (default: the spec's)")
    cg.add_argument("--grid", action="store_true",
                    help="compare the point-grid rules (Eq. 10, one covering step, per-axis steps) instead")
    c.add_argument("--out")
    c.set_defaults(func=cmd_calibrate)

    r = sub.add_parser("register", help="D2D registration of two .gmm maps: prints the 4x4 transform")
    r.add_argument("source", help="map to move (.gmm)")
    r.add_argument("target", help="map to move it onto (.gmm)")
    r.add_argument("--init", help="initial 4x4 transform (text, 4 rows of 4 numbers)")
    r.add_argument("--no-isoplanar", action="store_true", help="skip the isoplanar first stage")
    r.add_argument("--out", help="also write the transform here")
    r.set_defaults(func=cmd_register)

    t = sub.add_parser("table1", help="the paper's Table I: registration error per preset on the bunny")
    t.add_argument("--quick", action="store_true", help="a small, fast version (tests)")
    t.add_argument("--trials", type=_positive_int, default=100)
    t.add_argument("--pair-trials", type=_positive_int, default=10, help="starts for the real scan pair")
    t.add_argument("--k", type=int, default=64)
    t.add_argument("--km-iters", type=_positive_int, default=10)
    t.add_argument("--em-iters", type=_positive_int, default=25)
    t.add_argument("--presets", help="comma-separated (default: exp1..exp6)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--jobs", type=int, default=2, help="worker processes")
    t.add_argument("--out-dir", default="out")
    t.set_defaults(func=cmd_table1)

    o = sub.add_parser("odometry", help="frame-to-frame D2D odometry on TUM fr3 (the paper's Fig. 4)")
    o.add_argument("--quick", action="store_true", help="a small, fast version (tests)")
    o.add_argument("--n", type=_positive_int, default=30_000, help="points per frame after voxel filtering")
    o.add_argument("--k", type=int, default=128)
    o.add_argument("--frames", type=_positive_int, default=None, help="use only the first FRAMES frames")
    o.add_argument("--km-iters", type=_positive_int, default=10)
    o.add_argument("--em-iters", type=_positive_int, default=25)
    o.add_argument("--seed", type=int, default=0, help="seed of the random initialisation")
    o.add_argument("--out-dir", default="out")
    o.set_defaults(func=cmd_odometry)

    v = sub.add_parser("navigate", help="plan paths on GMM maps of a scene with obstacles (Fig. 5)")
    v.add_argument("--quick", action="store_true", help="a small, fast version (tests)")
    v.add_argument("--presets", default="exp1,exp3,exp5")
    v.add_argument("--scene", choices=["boxes", "sparse"], default="boxes",
                   help="boxes: four box obstacles; sparse: a box and three sparsely seen 0.2 m posts")
    v.add_argument("--n", type=_positive_int, default=30_000)
    v.add_argument("--k", type=int, default=64)
    v.add_argument("--km-iters", type=_positive_int, default=10)
    v.add_argument("--em-iters", type=_positive_int, default=25)
    v.add_argument("--seed", type=int, default=0)
    v.add_argument("--out-dir", default="out")
    v.set_defaults(func=cmd_navigate)

    p = sub.add_parser("fps", help="Table III: ms per pass and fps from the co-simulation's cycle counts")
    p.add_argument("--scene", default="room")
    p.add_argument("--n", type=_positive_int, default=90_000)
    p.add_argument("--ks", type=lambda s: [int(v) for v in s.split(",")], default=[32, 64, 128])
    p.add_argument("--preset", default="exp5")
    p.add_argument("--sim", choices=["verilator", "icarus"], default="verilator")
    p.add_argument("--k-max", type=int, default=None)
    p.add_argument("--clock-mhz", type=float, default=250.0)
    p.add_argument("--km-iters", type=_positive_int, default=10)
    p.add_argument("--em-iters", type=_positive_int, default=25)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/fps.json")
    p.set_defaults(func=cmd_fps)

    b = sub.add_parser("bench", help="frame time of the models vs scikit-learn (medians, ratios)")
    b.add_argument("--n", type=_positive_int, default=90_000)
    b.add_argument("--k", type=int, default=128)
    b.add_argument("--repeats", type=int, default=3)
    b.add_argument("--km-iters", type=_positive_int, default=10)
    b.add_argument("--em-iters", type=_positive_int, default=25)
    b.add_argument("--no-cosim", action="store_true", help="skip the full-frame co-simulation")
    b.add_argument("--out", default="out/bench.json")
    b.set_defaults(func=cmd_bench)
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"game: error: {exc}", file=sys.stderr)
        return 2
    except KeyError as exc:  # unknown preset
        print(f"game: error: {exc.args[0]}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
