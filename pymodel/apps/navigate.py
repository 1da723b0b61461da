"""GMM navigation (paper Section II-B, Fig. 5): a gradient field from the map's density and
a planner that follows it around obstacles to a goal.

Scenes (``SCENES``, ``nav_scene``): a 10 m x 6 m floor with walls and obstacles; the cloud samples
the vertical faces of walls and obstacles between 0 and 1 m height, in proportion to their length
times their density (1 for walls and boxes). ``boxes``: four box obstacles. ``sparse``: one box and
three 0.2 m posts across the straight path, sampled at a quarter of the walls' density (a thin
object far from a depth camera): the case in which the paper's all-8-bit map fails (Fig. 5: "an
object with too few points will not be constructed"). The robot moves in the plane z = ROBOT_Z.

Field: with the map density p(x) = sum_k pi_k N(x; mu_k, diag var_k), the potential is

    U(x) = |x - goal| + BETA * log(1 + p_r(x) / p_ref)

where p_r is the map convolved with the robot's footprint (every variance grows by
ROBOT_RADIUS^2, so the field reaches as far as the robot is wide) and p_ref is P_REF_REL times
the median of p_r at the components' means (the density of "being on a surface" of this map).
An attraction of unit slope plus a repulsion that grows with the density; the planner takes
fixed steps along -grad U, with the analytic gradient

    grad U = (x - goal) / |x - goal| + BETA * grad p_r / (p_ref + p_r),
    grad p_r = -sum_k pi_k N_k(x) (x - mu_k) / var_k.

A run succeeds when it comes within GOAL_TOL of the goal in MAX_STEPS steps without coming
closer than SAFE_CLEARANCE to the true obstacles; a path that stalls (a local minimum in front
of an obstacle: the failure the paper reports for all-8-bit maps) or collides fails.
Metrics: success, path length L, clearance (the least distance from the path to the true
obstacle geometry, not to the map).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .study import Study

ROBOT_Z = 0.5
ROBOT_RADIUS = 0.25
BETA = 1.5
# the density scale of the repulsion: P_REF_REL times the median density at the components'
# own means (so the field does not depend on how much surface the scene has)
P_REF_REL = 1.0
SAFE_CLEARANCE = 0.1  # m: a path that comes closer to an obstacle than this has collided
STEP = 0.02
GOAL_TOL = 0.1
MAX_STEPS = 3000

FLOOR = ((0.0, 0.0), (10.0, 6.0))
START = (1.0, 2.2)
GOAL = (9.2, 3.2)


@dataclass(frozen=True)
class NavScene:
    """Obstacles as (x0, y0, x1, y1) footprints, 1 m tall, each with its point density relative to the walls'."""

    obstacles: tuple
    density: tuple


def _post(x: float, y: float, half: float = 0.1) -> tuple:
    return (x - half, y - half, x + half, y + half)


def _on_path(x: float) -> float:
    """y of the straight line from START to GOAL at x."""
    return START[1] + (x - START[0]) * (GOAL[1] - START[1]) / (GOAL[0] - START[0])


SCENES = {
    "boxes": NavScene(obstacles=((2.5, 1.8, 3.3, 3.6), (5.0, 3.2, 5.8, 6.0), (5.0, 0.0, 5.8, 2.0),
                                 (7.2, 1.2, 7.9, 3.0)),
                      density=(1.0, 1.0, 1.0, 1.0)),
    "sparse": NavScene(obstacles=((2.5, 1.8, 3.3, 3.6), _post(4.6, _on_path(4.6)), _post(6.0, _on_path(6.0)),
                                  _post(7.4, _on_path(7.4))),
                       density=(1.0, 0.25, 0.25, 0.25)),
}


def nav_scene(n: int = 30_000, seed: int = 0, noise: float = 0.005, scene: str = "boxes") -> np.ndarray:
    """Points (n,3) on the vertical faces of the walls and obstacles, z in [0, 1] m."""
    sc = SCENES[scene]
    rng = np.random.default_rng(seed)
    (fx0, fy0), (fx1, fy1) = FLOOR
    segs = [((fx0, fy0), (fx1, fy0)), ((fx1, fy0), (fx1, fy1)), ((fx1, fy1), (fx0, fy1)), ((fx0, fy1), (fx0, fy0))]
    dens = [1.0] * 4
    for (x0, y0, x1, y1), d in zip(sc.obstacles, sc.density, strict=True):
        segs += [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))]
        dens += [d] * 4
    a = np.array([s[0] for s in segs])
    b = np.array([s[1] for s in segs])
    weights = np.linalg.norm(b - a, axis=1) * np.array(dens)
    which = rng.choice(len(segs), size=n, p=weights / weights.sum())
    u = rng.uniform(size=n)[:, None]
    xy = a[which] + u * (b[which] - a[which])
    z = rng.uniform(0.0, 1.0, size=n)
    return np.column_stack([xy, z]) + rng.normal(0.0, noise, size=(n, 3))


def clearance(xy: np.ndarray, scene: str = "boxes") -> np.ndarray:
    """Distance from points (M,2) to the nearest obstacle footprint or wall (0 inside)."""
    xy = np.atleast_2d(xy)
    (fx0, fy0), (fx1, fy1) = FLOOR
    d = np.minimum.reduce([xy[:, 0] - fx0, fx1 - xy[:, 0], xy[:, 1] - fy0, fy1 - xy[:, 1]])
    for x0, y0, x1, y1 in SCENES[scene].obstacles:
        dx = np.maximum.reduce([x0 - xy[:, 0], np.zeros(len(xy)), xy[:, 0] - x1])
        dy = np.maximum.reduce([y0 - xy[:, 1], np.zeros(len(xy)), xy[:, 1] - y1])
        d = np.minimum(d, np.hypot(dx, dy))
    return np.maximum(d, 0.0)


class Field:
    """Density and potential of a diagonal GMM in the robot's plane."""

    def __init__(self, pi, mu, var, goal, z: float = ROBOT_Z, radius: float = None):
        live = np.asarray(pi) > 0
        radius = ROBOT_RADIUS if radius is None else radius
        self.pi, self.mu = np.asarray(pi)[live], np.asarray(mu)[live]
        # the map convolved with the robot's footprint: every covariance grows by radius^2
        self.var = np.asarray(var)[live] + radius**2
        self.goal = np.asarray(goal, np.float64)
        self.z = z
        self.norm = self.pi / np.sqrt((2 * np.pi) ** 3 * np.prod(self.var, axis=1))
        self.p_ref = P_REF_REL * float(np.median(self.density(self.mu[:, :2])))

    def _x3(self, xy):
        xy = np.atleast_2d(np.asarray(xy, np.float64))
        return np.column_stack([xy, np.full(len(xy), self.z)])

    def density(self, xy) -> np.ndarray:
        d = self._x3(xy)[:, None, :] - self.mu[None]
        return (self.norm * np.exp(-0.5 * np.sum(d * d / self.var, axis=2))).sum(axis=1)

    def density_grad(self, xy) -> np.ndarray:
        d = self._x3(xy)[:, None, :] - self.mu[None]
        w = self.norm * np.exp(-0.5 * np.sum(d * d / self.var, axis=2))
        return -np.einsum("mk,mkj->mj", w, d / self.var)[:, :2]

    def potential(self, xy) -> np.ndarray:
        xy = np.atleast_2d(xy)
        return np.linalg.norm(xy - self.goal, axis=1) + BETA * np.log1p(self.density(xy) / self.p_ref)

    def grad(self, xy) -> np.ndarray:
        xy = np.atleast_2d(xy)
        v = xy - self.goal
        r = np.linalg.norm(v, axis=1, keepdims=True)
        att = np.where(r > 0, v / np.where(r > 0, r, 1.0), 0.0)
        return att + BETA * self.density_grad(xy) / (self.p_ref + self.density(xy))[:, None]


@dataclass
class Path2D:
    xy: np.ndarray
    reached: bool  # came within GOAL_TOL of the goal
    length: float
    clearance: float

    @property
    def success(self) -> bool:
        return self.reached and self.clearance >= SAFE_CLEARANCE


def plan(field: Field, start=START, goal=GOAL, step: float = STEP, max_steps: int = MAX_STEPS,
         scene: str = "boxes") -> Path2D:
    """Fixed-step descent of U; stops at the goal, after max_steps, or when stalled."""
    x = np.asarray(start, np.float64)
    goal = np.asarray(goal, np.float64)
    pts = [x.copy()]
    success = False
    for _ in range(max_steps):
        if np.linalg.norm(x - goal) < GOAL_TOL:
            success = True
            break
        g = field.grad(x)[0]
        n = np.linalg.norm(g)
        if n < 1e-9:
            break
        x = x - step * g / n
        pts.append(x.copy())
        # stalled: oscillating in place over the last 200 steps
        if len(pts) > 200 and np.linalg.norm(pts[-1] - pts[-200]) < 10 * step:
            break
    xy = np.array(pts)
    length = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    return Path2D(xy=xy, reached=success, length=length, clearance=float(clearance(xy, scene).min()))


def run(presets=("exp1", "exp3", "exp5"), k: int = 64, n: int = 30_000, seed: int = 0,
        km_iters: int = 10, em_iters: int = 25, scene: str = "boxes"):
    """Maps of the navigation scene for each preset, and the planned path on each."""
    from ..core.fitting import fit_map

    pts = nav_scene(n, seed, scene=scene)
    maps, paths = {}, {}
    for p in presets:
        maps[p] = fit_map(pts, k, p, km_iters, em_iters)
        paths[p] = plan(Field(maps[p].pi, maps[p].mu, maps[p].var, GOAL), scene=scene)
    return pts, maps, paths


def markdown(paths: dict, title: str) -> str:
    straight = float(np.linalg.norm(np.subtract(GOAL, START)))
    rows = [f"**{title}**", "", "| map | success | reached goal | path length L (m) | clearance (m) |",
            "|---|---|---|---:|---:|"]
    for p, r in paths.items():
        rows.append(f"| {p} | {'yes' if r.success else 'no'} | {'yes' if r.reached else 'no'} | "
                    f"{r.length:.2f} | {r.clearance:.3f} |")
    rows.append("")
    rows.append(f"Straight-line distance start-goal: {straight:.2f} m; success needs the goal within "
                f"{GOAL_TOL} m in {MAX_STEPS} steps of {STEP} m and a clearance of at least {SAFE_CLEARANCE} m.")
    return "\n".join(rows)


def plot(path, pts: np.ndarray, maps: dict, paths: dict, title: str, scene: str = "boxes") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse, Rectangle

    from .plot import save_png

    fig, axes = plt.subplots(1, len(maps), figsize=(5.5 * len(maps), 4), squeeze=False)
    for ax, (name, m) in zip(axes[0], maps.items(), strict=True):
        for x0, y0, x1, y1 in SCENES[scene].obstacles:
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.85"))
        for k in np.nonzero(m.pi > 0)[0]:
            ax.add_patch(Ellipse(m.mu[k, :2], 4 * np.sqrt(m.var[k, 0]), 4 * np.sqrt(m.var[k, 1]),
                                 fill=False, lw=0.5, color="tab:blue"))
        r = paths[name]
        ax.plot(r.xy[:, 0], r.xy[:, 1], "r-", lw=1.5, label=f"L = {r.length:.2f} m"
                + ("" if r.success else " (failed)"))
        ax.plot(*START, "go")
        ax.plot(*GOAL, "k*", ms=12)
        ax.set_xlim(FLOOR[0][0] - 0.2, FLOOR[1][0] + 0.2)
        ax.set_ylim(FLOOR[0][1] - 0.2, FLOOR[1][1] + 0.2)
        ax.set_aspect("equal")
        ax.set_title(name)
        ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    save_png(fig, path)


def study(presets=("exp1", "exp3", "exp5"), k: int = 64, n: int = 30_000, seed: int = 0, km_iters: int = 10,
          em_iters: int = 25, scene: str = "boxes", quick: bool = False) -> Study:
    """`game navigate`: maps of a scene for each preset and the path planned on each."""
    if quick:
        n, k, km_iters, em_iters = 6000, 24, 5, 8
    pts, maps, paths = run(presets, k, n, seed, km_iters, em_iters, scene=scene)
    title = f"GMM navigation, scene {scene}: {n} points, K={k}, maps {', '.join(presets)}"
    rec = {"protocol": {"scene": scene, "n_points": n, "k": k, "km_iters": km_iters, "em_iters": em_iters,
                        "seed": seed, "start": START, "goal": GOAL, "beta": BETA, "robot_radius": ROBOT_RADIUS},
           "paths": {p: {"success": r.success, "reached": r.reached, "length_m": r.length, "clearance_m": r.clearance,
                         "xy": r.xy.tolist()} for p, r in paths.items()}}
    stem = "navigate" if scene == "boxes" else f"navigate-{scene}"
    return Study(stem, markdown(paths, title), rec, lambda path: plot(path, pts, maps, paths, title, scene=scene))
