"""The `game` command: parses arguments and dispatches. The work is the package's (pymodel.mapping,
pymodel.apps, pymodel.hw); what is printed or written goes through pymodel.outputs."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
from pathlib import Path

from . import outputs, paths
from .core import regmap, spec
from .core.errors import InputError


def _int_at_least(lo: int):
    def parse(s: str) -> int:
        try:
            v = int(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {s!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"must be >= {lo}: {v}")
        return v

    return parse


_count = _int_at_least(0)  # seeds, M of --cold-every
_positive_int = _int_at_least(1)  # point counts, K, trials, jobs, repeats


def _iters(s: str) -> int:
    """An iteration count: 0 skips a phase; at most mapping.MAX_ITERS."""
    from .mapping import MAX_ITERS

    v = _count(s)
    if v > MAX_ITERS:
        raise argparse.ArgumentTypeError(f"must be <= {MAX_ITERS}: {v}")
    return v


def _positive_float(s: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {s!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a positive finite number: {s}")
    return v


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (the README's promise for every bad input): no usage block;
    ``game CMD -h`` shows it."""

    def error(self, message: str):
        outputs.error(f"{self.prog.removeprefix('game').strip() or 'game'}: {message} (see {self.prog} -h)")
        raise SystemExit(2)


def _int_list(s: str) -> list[int]:
    try:
        return [int(x) for x in s.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {s!r}") from None


def _k_value(s: str) -> int:
    """A component count K: 1..spec.k_max() (the IP's K_MAX, 128)."""
    v = _positive_int(s)
    if v > spec.k_max():
        raise argparse.ArgumentTypeError(f"must be in 1..{spec.k_max()}: {v}")
    return v


def _k_list(s: str) -> list[int]:
    return [_k_value(x) for x in s.split(",")]


def _fixed_preset(name: str | None, what: str) -> str:
    """A fixed-point preset's name for ``what`` (InputError for the float preset or an unknown one)."""
    pr = spec.preset(name)
    if pr.is_float:
        raise InputError(f"{what}: preset {pr.name} is the float reference; choose a fixed-point preset "
                         f"({', '.join(spec.fixed_preset_names())})")
    return pr.name


def _shared_data(what: str, rel: str, needs: str) -> Path:
    root = paths.shared_data_dir()
    if root is None or not (root / rel / needs).exists():
        raise InputError(f"{what} needs {rel} in ../shared/data (or $GAME_SHARED_DATA)")
    return root / rel


# ------------------------------------------------------------------ commands
def _refuse_unused(args, rules) -> None:
    """One rule for options: an option given where it does not apply is a one-line error (exit 2),
    never silently ignored. ``rules``: (flag, given, applies, where it applies) per option."""
    for flag, given, applies, where in rules:
        if given and not applies:
            raise InputError(f"{flag} applies to {where} only")


def _rtl_option_rules(args) -> list:
    rtl = args.backend == "rtl"
    return [("--sim", args.sim is not None, rtl, "--backend rtl"),
            ("--k-max", args.k_max is not None, rtl, "--backend rtl"),
            ("--clock-mhz", args.clock_mhz is not None, rtl, "--backend rtl (the frame rate from its cycles)"),
            ("--preset", args.preset is not None, args.backend != "float" or args.preset == "exp1",
             "--backend fixed and rtl (float is Exp1)")]


def _rtl_defaults(args) -> None:
    args.sim = args.sim or "verilator"
    args.clock_mhz = 250.0 if args.clock_mhz is None else args.clock_mhz


def cmd_fit(args) -> int:
    from tqdm import tqdm

    from . import api, mapping
    from .core import converge

    png = bool(args.input) and Path(args.input).suffix.lower() == ".png"
    cloud_file = bool(args.input) and not png
    xyz = cloud_file and Path(args.input).suffix.lower() in (".xyz", ".xyzn", ".xyzrgb", ".pts")
    _refuse_unused(args, _rtl_option_rules(args) + [
        ("--camera", args.camera is not None, png, "a depth image input (.png)"),
        ("--max-depth", args.max_depth is not None, png or bool(args.scene), "depth images (.png, depth scenes)"),
        ("--drop-invalid", args.drop_invalid, cloud_file, "point-cloud files"),
        ("--skip-bad-rows", args.skip_bad_rows, xyz, "XYZ/PTS files"),
        ("--mesh-sigma", args.mesh_sigma is not None, bool(args.mesh), "--mesh"),
        ("--seed", args.seed is not None, bool(args.scene) or args.init == "random",
         "synthetic scenes and --init random"),
    ])
    _rtl_defaults(args)
    args.seed = 0 if args.seed is None else args.seed
    args.mesh_sigma = 2.0 if args.mesh_sigma is None else args.mesh_sigma
    if args.mesh:
        from .apps import mesh

        mesh.check_mesh_path(args.mesh)
    outputs.preflight(args.out, args.report, args.plot, args.mesh, inputs=[args.input, args.camera])
    pts = mapping.load_points(args.input, args.scene, args.n, args.seed, args.camera, args.drop_invalid,
                              args.max_depth, args.skip_bad_rows)
    tol = converge.DEFAULT_TOL if args.tol == -1.0 else args.tol
    kw = dict(backend=args.backend, preset=args.preset, km_iters=args.km_iters, em_iters=args.em_iters, tol=tol,
              init=args.init, seed=args.seed, var_floor=args.var_floor, sim=args.sim, k_max=args.k_max,
              clock_mhz=args.clock_mhz)
    mapping.FitSettings(k=args.k, **kw).validate(pts.shape[0], cli=True)  # the flags' names in any message
    bar = tqdm(total=args.km_iters + args.em_iters, desc=f"{args.backend} K={args.k} N={pts.shape[0]}", unit="pass",
               disable=args.quiet or None)
    source = f"scene:{args.scene}" if args.scene else str(args.input)
    try:
        m = api.fit(pts, args.k, **kw, progress=bar.update, source=source)
    except RuntimeError as exc:  # the co-simulation failed or a pass differs from the model
        bar.close()
        outputs.note(str(exc))
        return 1
    bar.close()
    report = m.report
    for w in report["warnings"]:
        outputs.warning(w)
    if args.strict and report["warnings"]:
        outputs.error(f"--strict: {len(report['warnings'])} warning(s); no output written")
        return 2
    written = outputs.write_fit(m.result, pts, report, args.out, args.report, args.plot, args.mesh, args.mesh_sigma)
    if not args.quiet:
        outputs.print_fit(report, written)
    return 0


def cmd_view(args) -> int:
    from .apps import io, mesh

    offscreen = bool(args.png) or not mesh.has_display()
    png = (Path(args.png) if args.png else Path(args.map).with_suffix(".png")) if offscreen else None
    if png:
        outputs.preflight(png, inputs=[args.map, args.points])
    p = io.read_gmm(args.map)
    pts = io.load_cloud(args.points, drop_invalid=True) if args.points else None
    mesh.up_vector(args.up)
    if png:
        w, h = args.size
        with io.Outputs([png]) as out:
            out.file(png, lambda tmp: mesh.render_png(tmp, p, pts, args.sigma, (w, h), up=args.up))
            written = out.commit()
        outputs.line(f"wrote {written[0]} (offscreen rendering{'' if args.png else ': no display'})")
        return 0
    mesh.show(p, pts, args.sigma)
    return 0


def cmd_stream(args) -> int:
    from tqdm import tqdm

    from . import mapping
    from .apps import io, scenes, stream

    _refuse_unused(args, _rtl_option_rules(args) + [
        ("--rtl-frames", args.rtl_frames is not None, args.backend == "rtl", "--backend rtl")])
    _rtl_defaults(args)
    frames = []
    if args.scene:
        if args.max_depth is not None or args.camera:
            raise InputError("--max-depth and --camera apply to depth sequences, not to --scene")
        stems = [f"room-walk-{i:03d}" for i in range(args.frames or 16)]
        clouds = scenes.room_walk(len(stems), args.n, args.seed)
        source = f"scene:{args.scene}"
    else:
        if not args.camera:
            raise InputError("a depth sequence needs --camera camera.txt (fx fy cx cy depth_scale)")
        frames = stream.list_frames(args.depth)[: args.frames or None]
        cam = io.read_tum_camera(args.camera)
        stems = [f.stem for f in frames]
        clouds = stream.frame_clouds(frames, cam, args.n, args.max_depth)
        source = str(args.depth)
    out_dir = Path(args.out_dir)
    if len(set(stems)) != len(stems):
        raise InputError(f"{args.depth}: two frames share a name; their maps would overwrite each other in {out_dir}")
    report_path = args.report or out_dir / "stream.json"
    plot_path = args.plot or out_dir / "stream.png"
    maps = [out_dir / f"{st}.gmm" for st in stems]
    if args.depth and Path(args.depth).is_dir():  # a folder's every .png is a frame: never write one there
        for out in (report_path, plot_path, *maps):
            if Path(out).suffix.lower() == ".png" and Path(os.path.realpath(out)).parent == Path(
                    os.path.realpath(args.depth)):
                raise InputError(f"{out}: inside the sequence folder {args.depth}, where the next run would read "
                                 "it as a depth frame; write it elsewhere (--plot or --out-dir)")
    outputs.preflight(report_path, plot_path, *maps, dirs=[out_dir], inputs=[args.depth, args.camera, *frames])
    s = stream.StreamSettings(k=args.k, n=args.n, backend=args.backend, preset=args.preset, tol=args.tol,
                              km_iters=args.km_iters, em_iters=args.em_iters, cold_every=args.cold_every,
                              max_depth=args.max_depth, sim=args.sim, k_max=args.k_max, rtl_frames=args.rtl_frames,
                              clock_mhz=args.clock_mhz, compare_cold=args.compare_cold)
    bar = tqdm(total=len(stems), desc=f"stream {args.backend} K={args.k}", unit="frame", disable=args.quiet or None)

    def step(fr):
        bar.set_postfix(passes=fr.passes, stopped=fr.stopped)
        bar.update()

    try:
        res_list = mapping.stream(clouds, s, step)
    except RuntimeError as exc:  # the co-simulation failed or a pass differs from the model
        bar.close()
        outputs.note(str(exc))
        return 1
    bar.close()
    report = mapping.stream_report(res_list, s, source)
    outputs.write_stream(res_list, report, maps, report_path, plot_path)
    if not args.quiet:
        outputs.print_stream(report)
    return 0


def cmd_fps(args) -> int:
    from .apps import scenes
    from .hw import cosim

    _fixed_preset(args.preset, "game fps")
    outputs.preflight(args.out)
    if args.stream:
        args.ks = args.ks or [128]
        return _fps_stream(args)
    pts = scenes.load_scene(args.scene, n_target=args.n, seed=args.seed)
    t = cosim.table3(pts, args.ks or [32, 64, 128], args.preset, args.sim, args.k_max, args.clock_mhz,
                     args.km_iters, args.em_iters)
    for n in t["notes"]:
        outputs.note(f"fps: note: {n}")
    outputs.line(t["table"])
    outputs.write_json(args.out, t)
    return 0


def _fps_stream(args) -> int:
    """`game fps --stream`: the streaming rate on the TUM fr3 sequence from its cycles."""
    from tqdm import tqdm

    from . import mapping
    from .apps import io, scenes, stream

    tum = _shared_data("game fps --stream", scenes.TUM_FR3, "associations.txt")
    frames = stream.list_frames(tum / "associations.txt")
    cam = io.read_tum_camera(tum / "camera.txt")
    rows = []
    for k in args.ks:
        s = stream.StreamSettings(k=k, n=args.n, backend="rtl", preset=args.preset, km_iters=args.km_iters,
                                  em_iters=args.em_iters, sim=args.sim, k_max=args.k_max,
                                  rtl_frames=args.rtl_frames, clock_mhz=args.clock_mhz)
        with tqdm(total=len(frames), desc=f"stream K={k} N~{args.n}", unit="frame") as bar:
            res = mapping.stream(stream.frame_clouds(frames, cam, args.n), s, lambda _f: bar.update())
        rows.append(mapping.stream_report(res, s, f"{scenes.TUM_FR3}/associations.txt"))
    t = mapping.stream_fps_table(rows)
    outputs.line(t["table"])
    outputs.write_json(args.out, t)
    return 1 if any(r["summary"]["mismatches"] for r in rows) else 0


def cmd_spec(args) -> int:
    if args.check_docs:
        if not Path(args.check_docs).is_file():
            raise InputError(f"{args.check_docs}: no such file")
        if spec.markdown_table() not in Path(args.check_docs).read_text():
            outputs.note(f"{args.check_docs}: the derived-format table is out of date; paste `game spec --markdown`")
            return 1
        outputs.line(f"{args.check_docs}: derived-format table matches spec.json")
        return 0
    if args.c_presets or args.core:
        from .hw import coregen, psref
        sys.stdout.write(psref.c_presets() if args.c_presets else coregen.core_text())
        return 0
    if args.regs_write or args.regs_html or args.regs_h or args.regs_ipxact:
        from .hw import regsgen
        if args.regs_write:
            for path in regsgen.write_all():
                outputs.line(f"wrote {path.relative_to(paths.REPO)}")
            outputs.line("docs/registers.md: paste `game spec --regs-md` if the table changed")
        elif args.regs_html:
            outputs.line(f"wrote {regsgen.html(Path(args.regs_html))}")
        else:
            sys.stdout.write(regsgen.c_header() if args.regs_h else regsgen.ipxact())
        return 0
    if args.verilog:
        _fixed_preset(args.verilog, "game spec --verilog")
    text = (spec.verilog_header(args.verilog) if args.verilog else spec.phi_lut_hex(args.phi_hex) if args.phi_hex
            else spec.phi_lut_verilog() if args.phi_vh else regmap.verilog_header() if args.regs_vh
            else regmap.markdown() + "\n" if args.regs_md
            else json.dumps(spec.preset(args.json).as_dict(), indent=2) + "\n" if args.json
            else spec.markdown_table() + "\n")
    sys.stdout.write(text)
    return 0


def cmd_calibrate(args) -> int:
    from .apps import calibrate, scenes

    if args.preset:
        _fixed_preset(args.preset, "game calibrate")
    outputs.preflight(args.out)
    pts = scenes.load_scene(args.scene, n_target=args.n, seed=args.seed, max_depth=args.max_depth)
    if args.k > pts.shape[0]:
        raise InputError(f"--k {args.k} exceeds the scene's {pts.shape[0]} points")
    kind = next((k for k in ("rules", "grid", "floor", "rstd", "far", "stop") if getattr(args, k)), "g_frac")
    rows = []
    default = ["exp1", "exp5"] if kind == "stop" else spec.fixed_preset_names()
    for text, rec in calibrate.run(kind, pts, args.k, [args.preset] if args.preset else default,
                                   args.scene, em_iters=args.em_iters, f_rstd=args.f_rstd):
        outputs.line(text)
        rows.append(rec)
    outputs.write_json(args.out, rows)
    return 0


def cmd_register(args) -> int:
    import numpy as np

    from .apps import register

    outputs.preflight(args.out, inputs=[args.source, args.target, args.init])
    src, tgt = register.Mixture.from_file(args.source), register.Mixture.from_file(args.target)
    r = register.register(src, tgt, init=register.read_transform(args.init) if args.init else None,
                          isoplanar=not args.no_isoplanar)
    if not (np.all(np.isfinite(r.T)) and np.isfinite(r.score)):
        raise InputError(f"{args.source} onto {args.target}: the registration diverged (a non-finite transform or "
                         "score; maps of extreme scale?); nothing written")
    outputs.print_transform(r.T, r.score, r.iterations, r.success)
    if args.out:
        outputs.write_text(args.out, outputs.transform_text(r.T))
    return 0 if r.success else 1


def cmd_table1(args) -> int:
    from .apps import experiments

    bunny = _shared_data("game table1", "stanford_bunny", "reconstruction/bun_zipper.ply")
    presets = args.presets.split(",") if args.presets else spec.preset_names()
    for p in presets:
        spec.preset(p)
    outputs.preflight(dirs=[args.out_dir])
    outputs.write_study(args.out_dir, experiments.study_table1(
        bunny, args.k, args.trials, presets, args.seed, args.km_iters, args.em_iters, args.pair_trials, args.jobs,
        args.quick))
    return 0


def cmd_odometry(args) -> int:
    from .apps import odometry, scenes

    if args.scene and args.max_depth is not None:
        raise InputError("--max-depth applies to the TUM sequence, not to --scene room-walk")
    tum = None if args.scene else _shared_data("game odometry", scenes.TUM_FR3, "groundtruth.txt")
    outputs.preflight(dirs=[args.out_dir])
    outputs.write_study(args.out_dir, odometry.study(tum, args.n, args.k, args.frames, args.km_iters, args.em_iters,
                                                     args.seed, args.quick, args.max_depth, args.scene, args.tol))
    return 0


def cmd_navigate(args) -> int:
    from .apps import navigate

    presets = args.presets.split(",")
    for p in presets:
        spec.preset(p)
    outputs.preflight(dirs=[args.out_dir])
    outputs.write_study(args.out_dir, navigate.study(presets, args.k, args.n, args.seed, args.km_iters, args.em_iters,
                                                     args.scene, args.quick))
    return 0


def cmd_bench(args) -> int:
    from .hw.bench import run_bench

    if args.k > args.n:
        raise InputError(f"--k {args.k} exceeds --n {args.n}")
    outputs.preflight(args.out)
    report = run_bench(args.n, args.k, args.km_iters, args.em_iters, args.repeats, cosim=not args.no_cosim)
    outputs.write_json(args.out, report)
    outputs.line(f"wrote {args.out}")
    return 0


# ------------------------------------------------------------------ the parser
def build_parser() -> argparse.ArgumentParser:
    # options several subcommands share, declared once
    sched = _Parser(add_help=False)
    sched.add_argument("--km-iters", type=_iters, default=10, help="K-means passes (default 10)")
    sched.add_argument("--em-iters", type=_iters, default=25, help="EM passes (default 25)")
    seed = _Parser(add_help=False)
    seed.add_argument("--seed", type=_count, default=0, help="seed of synthetic scenes and random choices")
    quick = _Parser(add_help=False)
    quick.add_argument("--quick", action="store_true", help="a small, fast version (tests)")
    quick.add_argument("--out-dir", default="out")

    ap = _Parser(prog="game", description="GAME: GMM mapping engine (models, PS, tools)")
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    f = sub.add_parser("fit", parents=[sched], help="build a GMM map from a point cloud or a named scene")
    f.add_argument("--seed", type=_count, default=None,
                   help="seed of synthetic scenes and of --init random (default 0)")
    src = f.add_mutually_exclusive_group(required=True)
    src.add_argument("input", nargs="?", help="point cloud (.ply .pcd .xyz .pts) or TUM depth .png")
    src.add_argument("--scene", help="named scene: room, blobs, bunny, tum-fr3, pcl-office")
    f.add_argument("--k", type=_k_value, required=True, help="number of components (1..128)")
    f.add_argument("--n", type=_positive_int, default=None,
                   help="voxel-filter to about N points (within 10 %%; a smaller cloud is used as it is)")
    f.add_argument("--backend", choices=["float", "fixed", "rtl"], default="fixed",
                   help="float reference, bit-exact model, or the RTL in co-simulation")
    f.add_argument("--sim", choices=["verilator", "icarus"], default=None,
                   help="simulator (--backend rtl; default verilator)")
    f.add_argument("--k-max", type=_positive_int, default=None,
                   help="K_MAX of the RTL build (--backend rtl; default 128 on Verilator, next power of 2 on Icarus)")
    f.add_argument("--clock-mhz", type=_positive_float, default=None,
                   help="clock for the fps estimate (--backend rtl; default 250)")
    f.add_argument("--preset", default=None, help="fixed-point preset exp2..exp6 (default exp5)")
    f.add_argument("--tol", type=_positive_float, nargs="?", const=-1.0, default=None,
                   help="stop early: K-means and EM when a pass's parameter change is below TOL, K-means also "
                        "when its means repeat (without a value: pymodel.core.converge.DEFAULT_TOL, 0.01; "
                        "docs/numerics.md section 13); --km-iters and --em-iters become maxima")
    f.add_argument("--var-floor", type=_positive_float, default=None, metavar="M2",
                   help="a variance floor of UpdateParam in m^2, on top of reg_covar (1e-6, added) and, for "
                        "fixed, the grid's own floor (docs/numerics.md section 8); float and fixed backends")
    f.add_argument("--max-depth", type=_positive_float, default=None, metavar="M",
                   help="depth images: drop pixels farther than M metres (off unless given)")
    f.add_argument("--strict", action="store_true",
                   help="treat a grid warning (crowded cells, dropped points) as an error: exit 2, no output")
    f.add_argument("--init", choices=["interval", "random"], default="interval",
                   help="initial means: equal intervals (Alg. 3) or random points (--seed)")
    f.add_argument("--camera", help="intrinsics file for a depth PNG (TUM camera.txt format)")
    f.add_argument("--drop-invalid", action="store_true", help="drop NaN/inf points instead of failing")
    f.add_argument("--skip-bad-rows", action="store_true",
                   help="XYZ/PTS files: skip rows that are not numbers instead of failing")
    f.add_argument("--out", help="map file (.gmm, CSV); without it no map is written")
    f.add_argument("--report", help="JSON report")
    f.add_argument("--plot", help="PNG plot")
    f.add_argument("--mesh", metavar="PLY", help="the components as ellipsoid meshes, coloured by weight (PLY)")
    f.add_argument("--mesh-sigma", type=_positive_float, default=None, metavar="S",
                   help="with --mesh: ellipsoid semi-axes in standard deviations (default 2: 74 %% of a "
                        "component's mass)")
    f.add_argument("--quiet", action="store_true")
    f.set_defaults(func=cmd_fit)

    v = sub.add_parser("view", help="look at a map in 3-D: an open3d window, or an offscreen PNG without a display")
    v.add_argument("map", help="a .gmm map")
    v.add_argument("points", nargs="?", help="the cloud to draw with it (.ply .pcd .xyz .pts)")
    v.add_argument("--png", help="render offscreen to this PNG (default without a display: MAP with .png)")
    v.add_argument("--up", default="z", help="the axis drawn upwards: x, y, z, -x, -y, -z (default z; the bunny: y, "
                                             "a camera frame: -y)")
    v.add_argument("--sigma", type=_positive_float, default=2.0, help="ellipsoid semi-axes in standard deviations")
    v.add_argument("--size", type=_size, default=(1280, 960), metavar="WxH", help="image size (default 1280x960)")
    v.set_defaults(func=cmd_view)

    s = sub.add_parser("spec", help="print the numeric spec (derived table, Verilog params, phi LUT)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--markdown", action="store_true", help="derived-format table (default)")
    g.add_argument("--verilog", metavar="PRESET", help="Verilog localparams of a preset")
    g.add_argument("--phi-hex", metavar="PRESET", help="$readmemh image of the phi LUT")
    g.add_argument("--phi-vh", action="store_true", help="the phi ROM contents (rtl/phi_lut.vh)")
    g.add_argument("--regs-vh", action="store_true", help="register map localparams (rtl/kmem_regs.vh)")
    g.add_argument("--regs-md", action="store_true", help="register map table (docs/registers.md)")
    g.add_argument("--regs-h", action="store_true", help="register map C header (sw/include/kmem_regs.h, PeakRDL)")
    g.add_argument("--regs-ipxact", action="store_true", help="IP-XACT component (rtl/kmem_top.ipxact.xml)")
    g.add_argument("--regs-write", action="store_true",
                   help="rewrite every committed file generated from rtl/kmem_regs.rdl")
    g.add_argument("--regs-html", metavar="DIR", help="PeakRDL-html register documentation into DIR")
    g.add_argument("--core", action="store_true", help="the FuseSoC core file (game.core)")
    g.add_argument("--c-presets", action="store_true",
                   help="the presets for the C PS reference (sw/include/game_presets.h)")
    g.add_argument("--json", metavar="PRESET", help="all fields of a preset as JSON")
    g.add_argument("--check-docs", metavar="FILE", help="fail if FILE lacks the current table")
    s.set_defaults(func=cmd_spec)

    c = sub.add_parser("calibrate", parents=[seed], help="Eq. 10 choice of g's fractional length and the design "
                                                         "studies behind spec.json, on a scene")
    c.add_argument("--scene", default="room")
    c.add_argument("--n", type=_positive_int, default=90_000)
    c.add_argument("--k", type=_k_value, default=128)
    c.add_argument("--preset", default=None)
    c.add_argument("--em-iters", type=_count, default=25)
    c.add_argument("--max-depth", type=_positive_float, default=None, help="depth-image scenes: cut at this depth (m)")
    cg = c.add_mutually_exclusive_group()
    cg.add_argument("--rules", action="store_true", help="compare the per-pass g_frac rules instead")
    cg.add_argument("--floor", action="store_true",
                    help="compare UpdateParam's variance floors (one cell's noise, RStd's, none) instead")
    cg.add_argument("--far", action="store_true",
                    help="compare the far-point rules (dropped as in the paper, nearest by L1 or L2 in sigma)")
    cg.add_argument("--stop", action="store_true",
                    help="the convergence stop: passes and final loglik against the full schedule per tolerance "
                         "(default presets exp1, exp5)")
    cg.add_argument("--rstd", action="store_true",
                    help="compare RStd fractions (--f-rstd) with the A_SHIFT rule and a fixed A shift instead")
    c.add_argument("--f-rstd", type=_int_list, default=None,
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

    t = sub.add_parser("table1", parents=[sched, seed, quick],
                       help="the paper's Table I: registration error per preset on the bunny")
    t.add_argument("--trials", type=_positive_int, default=100)
    t.add_argument("--pair-trials", type=_positive_int, default=10, help="starts for the real scan pair")
    t.add_argument("--k", type=_k_value, default=64)
    t.add_argument("--presets", help="comma-separated (default: exp1..exp6)")
    t.add_argument("--jobs", type=_positive_int, default=2, help="worker processes")
    t.set_defaults(func=cmd_table1)

    o = sub.add_parser("odometry", parents=[sched, seed, quick],
                       help="frame-to-frame D2D odometry on TUM fr3 (the paper's Fig. 4)")
    o.add_argument("--n", type=_positive_int, default=30_000, help="points per frame after voxel filtering")
    o.add_argument("--k", type=_k_value, default=128)
    o.add_argument("--frames", type=_positive_int, default=None, help="use only the first FRAMES frames")
    o.add_argument("--max-depth", type=_positive_float, default=None, metavar="M",
                   help="drop pixels farther than M metres in every frame (off unless given)")
    o.add_argument("--scene", choices=["room-walk"], default=None,
                   help="the synthetic walk through the room (2 cm and 1 deg per frame, poses known) instead of TUM")
    o.add_argument("--tol", type=_positive_float, default=None,
                   help="the stream configurations' tolerance for warm frames (default: game stream's, 0.03)")
    o.set_defaults(func=cmd_odometry)

    v = sub.add_parser("navigate", parents=[sched, seed, quick],
                       help="plan paths on GMM maps of a scene with obstacles (Fig. 5)")
    v.add_argument("--presets", default="exp1,exp3,exp5")
    v.add_argument("--scene", choices=["boxes", "sparse"], default="boxes",
                   help="boxes: four box obstacles; sparse: a box and three sparsely seen 0.2 m posts")
    v.add_argument("--n", type=_positive_int, default=30_000)
    v.add_argument("--k", type=_k_value, default=64)
    v.set_defaults(func=cmd_navigate)

    m = sub.add_parser("stream", parents=[sched, seed],
                       help="one map per depth frame of a sequence, each frame warm-started from the last")
    msrc = m.add_mutually_exclusive_group(required=True)
    msrc.add_argument("depth", nargs="?", help="folder of depth PNGs (name order) or a TUM associations/depth list")
    msrc.add_argument("--scene", choices=["room-walk"],
                      help="a synthetic sequence instead: the depth camera walking through the room scene")
    m.add_argument("--camera", help="intrinsics file (TUM camera.txt format); needed for a depth sequence")
    m.add_argument("--frames", type=_positive_int, default=None, help="only the first FRAMES frames (room-walk: 16)")
    m.add_argument("--k", type=_k_value, required=True, help="number of components (1..128)")
    m.add_argument("--n", type=_positive_int, default=None, help="voxel-filter every frame to about N points")
    m.add_argument("--backend", choices=["float", "fixed", "rtl"], default="fixed")
    m.add_argument("--preset", default=None, help="fixed-point preset exp2..exp6 (default exp5)")
    m.add_argument("--tol", type=_positive_float, default=None,
                   help="warm frames stop when a pass's parameter change is below TOL (default "
                        "pymodel.core.converge.STREAM_TOL, 0.03; cold frames use the single-frame default 0.01; "
                        "docs/numerics.md section 13); --km-iters and --em-iters are the maxima")
    m.add_argument("--cold-every", type=_count, default=0, metavar="M",
                   help="a cold start (K-means, then EM) every M frames (default 0: the first frame only)")
    m.add_argument("--max-depth", type=_positive_float, default=None, metavar="M", help="drop pixels beyond M metres")
    m.add_argument("--sim", choices=["verilator", "icarus"], default=None, help="--backend rtl (default verilator)")
    m.add_argument("--k-max", type=_positive_int, default=None, help="K_MAX of the RTL build (--backend rtl)")
    m.add_argument("--rtl-frames", type=_positive_int, default=None,
                   help="--backend rtl: only the first R frames on the RTL, the rest on the bit-exact model")
    m.add_argument("--clock-mhz", type=_positive_float, default=None,
                   help="--backend rtl: clock for the fps figures (default 250)")
    m.add_argument("--compare-cold", action="store_true",
                   help="also map every frame with the full cold schedule (on the model) and report the difference "
                        "in log-likelihood (slow: the evidence behind docs/results.md, not for deployment)")
    m.add_argument("--out-dir", required=True, help="folder for the maps (<frame>.gmm), the report and the plot")
    m.add_argument("--report", help="JSON report (default OUT_DIR/stream.json)")
    m.add_argument("--plot", help="PNG of passes and log-likelihood per frame (default OUT_DIR/stream.png)")
    m.add_argument("--quiet", action="store_true")
    m.set_defaults(func=cmd_stream)

    p = sub.add_parser("fps", parents=[sched, seed],
                       help="Table III: ms per pass and fps from the co-simulation's cycle counts")
    p.add_argument("--scene", default="room")
    p.add_argument("--n", type=_positive_int, default=90_000)
    p.add_argument("--ks", type=_k_list, default=None, help="K values (default 32,64,128; with --stream 128)")
    p.add_argument("--preset", default="exp5")
    p.add_argument("--sim", choices=["verilator", "icarus"], default="verilator")
    p.add_argument("--k-max", type=_positive_int, default=None)
    p.add_argument("--clock-mhz", type=_positive_float, default=250.0)
    p.add_argument("--stream", action="store_true",
                   help="the streaming rate instead (game stream on the TUM fr3 sequence, the first --rtl-frames "
                        "frames on the RTL, the rest on the model)")
    p.add_argument("--rtl-frames", type=_positive_int, default=3, help="--stream: frames co-simulated")
    p.add_argument("--out", default="out/fps.json")
    p.set_defaults(func=cmd_fps)

    b = sub.add_parser("bench", parents=[sched], help="frame time of the models vs scikit-learn (medians, ratios)")
    b.add_argument("--n", type=_positive_int, default=90_000)
    b.add_argument("--k", type=_k_value, default=128)
    b.add_argument("--repeats", type=_positive_int, default=3)
    b.add_argument("--no-cosim", action="store_true", help="skip the full-frame co-simulation")
    b.add_argument("--out", default="out/bench.json")
    b.set_defaults(func=cmd_bench)
    for cmd in sub.choices.values():
        cmd.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    return ap


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH, e.g. 1280x960, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"width and height must be in 16..8192, got {text!r}")
    return w, h


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _tol_alone(argv: list[str]) -> list[str]:
    """`--tol` takes an optional value: `game fit --tol cloud.ply` would read the file name as it.
    A --tol followed by something that is not a number gets no value (moved after that argument)."""
    out = list(argv)
    for i, a in enumerate(out[:-1]):
        if a == "--tol" and not out[i + 1].startswith("-") and not _is_number(out[i + 1]):
            out[i], out[i + 1] = out[i + 1], a
            break
    return out


class _Terminated(BaseException):
    """SIGTERM or SIGHUP, raised where the program is, so that every ``with Outputs`` and
    atomic write on the way out removes its temporary files, as Ctrl-C's KeyboardInterrupt does."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, _frame):
    raise _Terminated(signum)


@contextlib.contextmanager
def _terminating_signals():
    """SIGTERM and SIGHUP raise :class:`_Terminated` while the command runs (the previous handlers
    come back after it: main may be called in a process that has its own)."""
    sigs = [signal.SIGTERM, signal.SIGHUP]
    try:
        old = {s: signal.signal(s, _raise_terminated) for s in sigs}
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def main(argv: list[str] | None = None) -> int:
    """Exit status: 0 success; 2 bad input or arguments (one line); 1 an internal error (one line, the
    traceback with --debug) or a failed co-simulation; 128 + the signal on Ctrl-C (130), SIGTERM (143)
    or SIGHUP (129), temporary files removed and previous outputs as they were."""
    try:
        args = build_parser().parse_args(_tol_alone(sys.argv[1:] if argv is None else argv))
    except SystemExit as exc:  # -h (0) or a bad argument (2, one line already printed)
        return int(exc.code or 0)
    try:
        with _terminating_signals():
            return args.func(args)
    except InputError as exc:
        outputs.error(str(exc))
        return 2
    except KeyboardInterrupt:
        outputs.error("interrupted (Ctrl-C); outputs left as they were")
        return 128 + signal.SIGINT
    except _Terminated as exc:
        outputs.error(f"terminated by {signal.Signals(exc.signum).name}; outputs left as they were")
        return 128 + exc.signum
    except Exception as exc:
        if args.debug:
            raise
        msg = str(exc).splitlines()[0] if str(exc) else ""
        outputs.error(f"internal error: {type(exc).__name__}: {msg} (rerun with --debug for the traceback)")
        return 1


if __name__ == "__main__":
    sys.exit(main())
