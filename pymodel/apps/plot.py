"""Map plots: points and 2-sigma ellipses of the components in three projections (PNG)."""

from __future__ import annotations

import numpy as np

from ..core.update import Params


def save_png(fig, path) -> None:
    """Write a matplotlib figure as PNG (atomically: no half-written file) and close it."""
    import io as _io

    import matplotlib.pyplot as plt

    from .io import atomic_write

    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write(path, buf.getvalue())


def plot_map(path, points: np.ndarray, p: Params, title: str = "", max_points: int = 20000, seed: int = 0):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse

    rng = np.random.default_rng(seed)
    pts = points if points.shape[0] <= max_points else points[rng.choice(points.shape[0], max_points, False)]
    live = p.pi > 0
    fig, axes = plt.subplots(1, 3, figsize=(15, 5))
    for ax, (i, j, lab) in zip(axes, [(0, 1, "top (x-y)"), (0, 2, "front (x-z)"), (1, 2, "side (y-z)")],
                              strict=True):
        ax.scatter(pts[:, i], pts[:, j], s=0.2, c="0.6", rasterized=True)
        for k in np.nonzero(live)[0]:
            w, h = 4.0 * np.sqrt(p.var[k, i]), 4.0 * np.sqrt(p.var[k, j])
            ax.add_patch(Ellipse((p.mu[k, i], p.mu[k, j]), w, h, fill=False, lw=0.7, color="tab:red"))
        ax.set_title(lab)
        ax.set_xlabel("xyz"[i] + " [m]")
        ax.set_ylabel("xyz"[j] + " [m]")
        ax.set_aspect("equal", adjustable="datalim")
    fig.suptitle(title or f"GMM map: K = {p.k} ({int(live.sum())} live), 2-sigma ellipses")
    fig.tight_layout()
    save_png(fig, path)
