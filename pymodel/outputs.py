"""Everything the `game` command prints or writes, in one place: one-line messages on stderr, the
summaries on stdout, and the output files (maps, reports, plots, experiment records). A command's
outputs are checked before its work starts (:func:`preflight`) and written all-or-nothing
(pymodel.apps.io.Outputs): a run that fails leaves every previous output as it was."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .apps import io


def error(msg: str) -> None:
    print(f"game: error: {msg}", file=sys.stderr)


def warning(msg: str) -> None:
    print(f"game: warning: {msg}", file=sys.stderr)


def note(msg: str) -> None:
    print(f"game: {msg}", file=sys.stderr)


def line(text: str = "") -> None:
    print(text, flush=True)


# ------------------------------------------------------------------ game fit
def preflight(*paths, dirs=(), inputs=()) -> None:
    """Refuse now, before the work, any output file or folder that could not be written, and any
    output that is one of the command's ``inputs`` (InputError)."""
    io.Outputs(paths, inputs=inputs)
    for d in dirs:
        io.check_dir_target(d)


def write_fit(res, points: np.ndarray, report: dict, out: str | None, report_path: str | None,
              plot_path: str | None, mesh_path: str | None = None, mesh_sigma: float = 2.0) -> list[str]:
    """The map (.gmm), the JSON report, the plot and the ellipsoid mesh (PLY), those asked for, all or
    none; returns what was written."""
    from .apps.plot import plot_map

    with io.Outputs([out, report_path, plot_path, mesh_path]) as batch:
        if out:
            batch.text(out, io.gmm_text(res.params))
        if report_path:
            batch.text(report_path, io.json_text(report))
        if plot_path:
            title = (f"{report['input']}: {report['backend']} {report['preset']}, K={report['k']}, "
                     f"N={report['n_points']}")
            batch.file(plot_path, lambda tmp: plot_map(tmp, points, res.params, title=title))
        if mesh_path:
            from .apps import mesh

            batch.file(mesh_path, lambda tmp: mesh.write_ply(tmp, res.params, mesh_sigma))
        return batch.commit()


def print_fit(report: dict, written: list[str]) -> None:
    if report["backend"] == "rtl":
        print_rtl(report["rtl"])
    print(f"{report['backend']}/{report['preset']}: N={report['n_points']} K={report['k']} passes "
          f"km={report['passes']['km']} em={report['passes']['em']} ({report['stopped']}) "
          f"loglik={report['final_loglik']:.4f} "
          f"dropped(last)={report['dropped_points'][-1]} live={report['live_components']} wall={report['wall_s']:.1f}s")
    if written:
        print("wrote " + ", ".join(written))


def print_rtl(r: dict) -> None:
    cyc = r["cycles_per_pass"]
    print(f"rtl ({r['sim']}, K_MAX={r['k_max']}, {r['data_width']}-bit AXI): cycles per pass " +
          " ".join(str(c) for c in cyc))
    f = r["fps"]
    chk = r["bit_exact"]
    print(f"  bit-exact vs pymodel.core.fixed: {chk['checked_passes']} passes checked, {chk['mismatches']} mismatches")
    print(f"  total {f['cycles_total']} cycles = {f['ip_ms']:.3f} ms at {f['clock_mhz']:g} MHz "
          f"({f['ms_per_pass_mean']:.3f} ms per pass): {f['ip_fps']:.1f} fps for the IP alone; "
          f"{f['system_fps']:.1f} fps with the PS model ({f['ps_us_per_pass']:g} us per pass + "
          f"{f['ps_ns_per_point']:g} ns per point, docs/cosim.md)")


# ------------------------------------------------------------------ game stream
def write_stream(frames, report: dict, maps, report_path, plot_path) -> list[str]:
    """One map per frame, the report and the plot, all or none."""
    from .apps import stream

    with io.Outputs([*maps, report_path, plot_path]) as batch:
        for target, fr in zip(maps, frames, strict=True):
            batch.text(target, io.gmm_text(fr.params))
        batch.text(report_path, io.json_text(report))
        title = (f"{report['input']}: {report['backend']} {report['preset']}, K={report['k']}, "
                 f"{len(frames)} frames, tol {report['tol']:g}")
        batch.file(plot_path, lambda tmp: stream.plot(tmp, frames, title))
        return batch.commit()


def print_stream(report: dict) -> None:
    sm = report["summary"]
    warm = "" if sm["passes_mean_warm"] is None else (f", warm frames {sm['passes_mean_warm']:.2f} "
                                                        f"(max {sm['passes_max_warm']})")
    print(f"{report['backend']}/{report['preset']}: {sm['frames']} frames, K={report['k']}: passes per frame "
          f"{sm['passes_mean']:.2f}{warm}; stopped {sm['stopped']}; re-seeded {sm['reseeded_total']}; "
          f"mean loglik {sm['loglik_mean']:.4f}")
    c = sm["loglik_minus_cold"]
    if c:
        print(f"  loglik minus the cold full schedule's, per frame: mean {c['mean']:+.3f}, "
              f"min {c['min']:+.3f}, max {c['max']:+.3f}")
    if report["backend"] == "rtl":
        print(f"  bit-exact vs pymodel.core.fixed: {sm['rtl_frames']} frame(s) on the RTL, "
              f"{sm['mismatches']} mismatches")
    f = report["fps"]
    if f:
        for what in ("all", "warm"):
            r = f[what]
            if r:
                print(f"  {what} frames: {r['ip_fps']:.1f} fps for the IP alone at {f['clock_mhz']:g} MHz, "
                      f"{r['system_fps']:.1f} fps with the PS model ({f['cycles_rule']})")
    print(f"wrote {len(report['frames'])} maps, the report and the plot")


# ------------------------------------------------------------------ experiments and records
def write_study(out_dir: str | Path, study) -> None:
    """An experiment's markdown (printed and <stem>.md), JSON record and figure, in ``out_dir``."""
    out = Path(out_dir)
    print(study.text)
    names = [out / f"{study.stem}.json", out / f"{study.stem}.md"] + ([out / f"{study.stem}.png"] if study.plot else [])
    with io.Outputs(names) as batch:
        batch.text(names[0], io.json_text(study.record))
        batch.text(names[1], study.text + "\n")
        if study.plot:
            batch.file(names[2], study.plot)
        print("wrote " + ", ".join(batch.commit()))


def write_json(path: str | Path | None, obj) -> None:
    if path:
        io.write_json(path, obj)


def write_text(path: str | Path, text: str) -> None:
    io.atomic_write(path, text)


def print_transform(T: np.ndarray, score: float, iterations: int, success: bool) -> None:
    np.savetxt(sys.stdout, T, fmt="%.9f")
    print(f"score {score:.6f}  iterations {iterations}  {'converged' if success else 'NOT converged'}")


def transform_text(T: np.ndarray) -> str:
    return "\n".join(" ".join(f"{v:.9f}" for v in row) for row in T) + "\n"
