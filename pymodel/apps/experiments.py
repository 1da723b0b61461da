"""The paper's Table I on the Stanford Bunny: registration error of maps built with each
fixed-point preset (docs/results.md has the protocol and the numbers).

Protocol (``table1``): for each trial, a rigid transform with rotations uniform in +-15 deg
about each axis (x, y, z Euler angles) and translations uniform in +-5 cm per axis; the
bunny is transformed *and its points shuffled* (so the map of the moved cloud starts its
K-means from other points: with the original order the two maps would be copies and the
experiment would measure nothing); a K = 64 map of the moved cloud is registered (D2D,
from the identity) onto the map of the original; errors are the geodesic angle (deg) and
the translation distance (mm) between the estimate and the truth. Every preset sees the
same transforms and permutations (one seed).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from .. import paper
from ..core import spec
from ..core.fitting import fit_map
from . import register
from .study import Study


def random_transform(rng: np.random.Generator, max_deg: float = 15.0, max_t: float = 0.05) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", rng.uniform(-max_deg, max_deg, 3), degrees=True).as_matrix()
    T[:3, 3] = rng.uniform(-max_t, max_t, 3)
    return T


def apply(T: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ T[:3, :3].T + T[:3, 3]


@dataclass
class Trial:
    T: np.ndarray
    perm: np.ndarray


def make_trials(n_points: int, trials: int, seed: int) -> list[Trial]:
    rng = np.random.default_rng(seed)
    return [Trial(T=random_transform(rng), perm=rng.permutation(n_points)) for _ in range(trials)]


def _run_one(job):
    pts, k, preset_name, km, em, ref_map, trial = job
    moved = apply(trial.T, pts)[trial.perm]
    m = fit_map(moved, k, preset_name, km, em)
    r = register.register(ref_map, m)
    return preset_name, register.rotation_error_deg(r.T, trial.T), \
        1000.0 * register.translation_error(r.T, trial.T), r.score


def table1(points: np.ndarray, k: int = 64, trials: int = 100, presets=None, seed: int = 0,
           km_iters: int = 10, em_iters: int = 25, processes: int = 2, progress: bool = True) -> dict:
    """Registration errors per preset: {preset: {rot_deg: [...], trans_mm: [...], score: [...]}}."""
    from multiprocessing import get_context

    from tqdm import tqdm

    presets = list(presets or spec.preset_names())
    maps = {p: fit_map(points, k, p, km_iters, em_iters) for p in presets}
    tr = make_trials(points.shape[0], trials, seed)
    jobs = [(points, k, p, km_iters, em_iters, maps[p], t) for t in tr for p in presets]
    out = {p: {"rot_deg": [], "trans_mm": [], "score": []} for p in presets}
    with get_context("fork").Pool(processes) as pool:
        it = pool.imap(_run_one, jobs, chunksize=1)
        for name, rot, trans, score in tqdm(it, total=len(jobs), desc="table1", unit="map",
                                            disable=not progress or None):
            out[name]["rot_deg"].append(rot)
            out[name]["trans_mm"].append(trans)
            out[name]["score"].append(score)
    return out


def scan_pair(root: Path, a: str = "bun000", b: str = "bun045"):
    """Two raw bunny scans and the ground-truth transform carrying scan b into scan a's frame."""
    from .io import load_cloud

    poses = {}
    for line in (root / "data" / "bun.conf").read_text().splitlines():
        f = line.split()
        if len(f) == 9 and f[0] == "bmesh":
            q = np.array([float(v) for v in f[5:9]])
            T = np.eye(4)
            T[:3, :3] = Rotation.from_quat(q).as_matrix().T  # p_common = R(q)^T p_scan + t
            T[:3, 3] = [float(v) for v in f[2:5]]
            poses[Path(f[1]).stem] = T
    pa, pb = load_cloud(root / "data" / f"{a}.ply"), load_cloud(root / "data" / f"{b}.ply")
    return pa, pb, np.linalg.inv(poses[a]) @ poses[b]


PAIR_PERTURB = (5.0, 0.01)  # deg per axis, metres per axis: the starts of the scan-pair registration


def scan_pair_errors(root: Path, k: int = 64, presets=None, trials: int = 10, seed: int = 1,
                     km_iters: int = 10, em_iters: int = 25, a: str = "bun000", b: str = "bun045") -> dict:
    """Maps of two real partial scans, registered from the ground truth perturbed by up to
    PAIR_PERTURB (an odometry-like start: the scans are 45 deg apart on the turntable, and
    with a partial overlap the centroid start of :func:`register.register` does not apply)."""
    pa, pb, T_true = scan_pair(root, a, b)
    rng = np.random.default_rng(seed)
    inits = [T_true @ random_transform(rng, *PAIR_PERTURB) for _ in range(trials)]
    out = {}
    for p in presets or spec.preset_names():
        ma, mb = fit_map(pa, k, p, km_iters, em_iters), fit_map(pb, k, p, km_iters, em_iters)
        rot, trans = [], []
        for T0 in inits:
            r = register.register(mb, ma, init=T0)
            rot.append(register.rotation_error_deg(r.T, T_true))
            trans.append(1000.0 * register.translation_error(r.T, T_true))
        out[p] = {"rot_deg": rot, "trans_mm": trans}
    return out


def summarise(errs: dict) -> dict:
    return {p: {"rot_mean": float(np.mean(v["rot_deg"])), "rot_median": float(np.median(v["rot_deg"])),
                "trans_mean": float(np.mean(v["trans_mm"])), "trans_median": float(np.median(v["trans_mm"])),
                "n": len(v["rot_deg"])} for p, v in errs.items()}


def paired(errs: dict, ref: str = "exp1") -> dict:
    """The paired view: per trial, each preset's error minus ``ref``'s on the same moved cloud (the
    trials are in the same order for every preset); mean and a 95 % t-interval of the differences.
    The map-to-map error common to all presets cancels, so quantisation's own cost shows."""
    from scipy.stats import t as student_t

    if ref not in errs:
        return {}
    out = {}
    for p, v in errs.items():
        if p == ref:
            continue
        row = {"n": len(v["rot_deg"])}
        for key, unit in (("rot_deg", "rot"), ("trans_mm", "trans")):
            d = np.asarray(v[key], np.float64) - np.asarray(errs[ref][key], np.float64)
            row[f"{unit}_diff_mean"] = float(d.mean())
            if d.size > 1:  # one trial has no interval (null in the JSON)
                half = float(student_t.ppf(0.975, d.size - 1) * d.std(ddof=1) / np.sqrt(d.size))
                row[f"{unit}_ci95"] = [float(d.mean() - half), float(d.mean() + half)]
            else:
                row[f"{unit}_ci95"] = None
        out[p] = row
    return out


def markdown_paired(pair: dict, title: str, ref: str = "exp1") -> str:
    rows = [f"**{title}**", "",
            f"| preset | rotation − {ref} (deg), mean | 95 % interval | translation − {ref} (mm), mean "
            "| 95 % interval | paper: rotation − float | paper: translation − float |",
            "|---|---:|---|---:|---|---:|---:|"]
    pref = paper.TABLE1[ref]

    def ci(v):
        return "—" if v is None else f"[{v[0]:+.4f}, {v[1]:+.4f}]"

    for p, s in pair.items():
        pr, pt = paper.TABLE1.get(p, (float("nan"), float("nan")))
        rows.append(f"| {p} | {s['rot_diff_mean']:+.4f} | {ci(s['rot_ci95'])} | "
                    f"{s['trans_diff_mean']:+.4f} | {ci(s['trans_ci95'])} | "
                    f"{pr - pref[0]:+.3f} | {pt - pref[1]:+.3f} |")
    return "\n".join(rows)


def markdown(summary: dict, title: str) -> str:
    rows = [f"**{title}**", "",
            "| preset | rotation mean (deg) | rotation median | translation mean (mm) | translation median |"
            " paper rotation | paper translation |",
            "|---|---:|---:|---:|---:|---:|---:|"]
    for p, s in summary.items():
        pr, pt = paper.TABLE1.get(p, (float("nan"), float("nan")))
        rows.append(f"| {p} | {s['rot_mean']:.3f} | {s['rot_median']:.3f} | {s['trans_mean']:.3f} | "
                    f"{s['trans_median']:.3f} | {pr} | {pt} |")
    return "\n".join(rows)


def plot_errors(path, errs: dict, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import save_png

    names = list(errs)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, key, lab in ((axes[0], "rot_deg", "rotation error (deg)"), (axes[1], "trans_mm", "translation error (mm)")):
        ax.boxplot([errs[n][key] for n in names], showfliers=False)
        ax.set_xticks(range(1, len(names) + 1), names)
        ax.plot(range(1, len(names) + 1), [paper.TABLE1.get(n, (np.nan, np.nan))[key == "trans_mm"] for n in names],
                "r*", label="paper (mean)")
        ax.set_ylabel(lab)
        ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    save_png(fig, path)


def study_table1(bunny_dir: Path, k: int = 64, trials: int = 100, presets=None, seed: int = 0, km_iters: int = 10,
                 em_iters: int = 25, pair_trials: int = 10, jobs: int = 2, quick: bool = False) -> Study:
    """`game table1`: the protocol above on the bunny in ``bunny_dir`` (and its real scan pair)."""
    from .io import load_cloud, voxel_downsample_to

    pts = load_cloud(bunny_dir / "reconstruction" / "bun_zipper.ply")
    if quick:
        pts = voxel_downsample_to(pts, 4000)
        trials, k, km_iters, em_iters, pair_trials = min(trials, 2), min(k, 16), 3, 5, 1
    presets = list(presets or spec.preset_names())
    errs = table1(pts, k, trials, presets, seed, km_iters, em_iters, processes=jobs)
    summ = summarise(errs)
    title = f"Table I: bunny N={pts.shape[0]} K={k}, {trials} trials (+-15 deg, +-5 cm), seed {seed}"
    text = markdown(summ, title)
    pair = paired(errs)
    if pair:
        text += "\n\n" + markdown_paired(pair, f"Paired: each preset's error minus float's on the same {trials} "
                                                f"moved clouds")
    rec = {"protocol": {"n_points": int(pts.shape[0]), "k": k, "trials": trials, "seed": seed, "km_iters": km_iters,
                        "em_iters": em_iters}, "summary": summ, "paired": pair, "errors": errs}
    if pair_trials and (bunny_dir / "data" / "bun045.ply").exists():
        perrs = scan_pair_errors(bunny_dir, k, presets, pair_trials, seed + 1, km_iters, em_iters)
        psum = summarise(perrs)
        text += "\n\n" + markdown(psum, f"Real scans bun045 -> bun000 (partial overlap), K={k}, {pair_trials} starts "
                                         f"at the ground truth perturbed by up to +-{PAIR_PERTURB[0]:g} deg, "
                                         f"+-{PAIR_PERTURB[1] * 100:g} cm")
        rec["scan_pair"] = {"summary": psum, "errors": perrs}
    return Study("table1", text, rec, lambda path: plot_errors(path, errs, title))
