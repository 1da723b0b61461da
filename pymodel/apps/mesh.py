"""A map in 3-D: its components as ellipsoid meshes (one PLY that MeshLab, CloudCompare and open3d
read), an offscreen PNG rendering of them with the cloud, or an open3d window where there is a screen.

Each live component k becomes an axis-aligned ellipsoid with semi-axes ``sigma`` * sqrt(var_k) (2
standard deviations by default: about 74 % of a 3-D Gaussian's mass lies inside), centred on mu_k,
coloured by weight (viridis, the heaviest component yellow). Empty components (weight 0) are left out.
Offscreen rendering uses open3d's Filament renderer, which needs Vulkan (Debian's libvulkan1 and
mesa-vulkan-drivers, software llvmpipe; `make setup` installs them).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from ..core.update import Params

SPHERE_SUBDIVISIONS = 2  # an icosphere: 162 vertices, 320 triangles per component, no poles


def _unit_sphere():
    import open3d as o3d

    s = o3d.geometry.TriangleMesh.create_icosahedron(radius=1.0).subdivide_midpoint(SPHERE_SUBDIVISIONS)
    v = np.asarray(s.vertices)
    return v / np.linalg.norm(v, axis=1, keepdims=True), np.asarray(s.triangles)


def weight_colours(w: np.ndarray) -> np.ndarray:
    """RGB in [0, 1] per component from its weight relative to the heaviest (viridis)."""
    from matplotlib import colormaps

    w = np.asarray(w, np.float64)
    top = w.max() if w.size and w.max() > 0 else 1.0
    return colormaps["viridis"](w / top)[:, :3]


def ellipsoids(p: Params, sigma: float = 2.0):
    """One open3d TriangleMesh holding every live component's ellipsoid (vertex colours by weight)."""
    import open3d as o3d

    if not (sigma > 0 and np.isfinite(sigma)):
        raise InputError(f"the ellipsoid size must be a positive number of standard deviations, got {sigma}")
    live = np.nonzero(np.asarray(p.pi) > 0)[0]
    if live.size == 0:
        raise InputError("the map has no live component (every weight is 0): nothing to draw")
    v0, t0 = _unit_sphere()
    axes = sigma * np.sqrt(np.asarray(p.var, np.float64)[live])  # (L, 3)
    verts = (v0[None, :, :] * axes[:, None, :] + np.asarray(p.mu, np.float64)[live][:, None, :]).reshape(-1, 3)
    tris = (t0[None, :, :] + (np.arange(live.size) * v0.shape[0])[:, None, None]).reshape(-1, 3)
    cols = np.repeat(weight_colours(np.asarray(p.pi)[live]), v0.shape[0], axis=0)
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(verts), o3d.utility.Vector3iVector(tris))
    m.vertex_colors = o3d.utility.Vector3dVector(cols)
    m.compute_vertex_normals()
    return m


def write_ply(path: str | os.PathLike, p: Params, sigma: float = 2.0) -> None:
    """The ellipsoids as one binary PLY (vertex colours and normals) at ``path`` (no staging)."""
    import open3d as o3d

    m = ellipsoids(p, sigma)
    if not o3d.io.write_triangle_mesh(str(path), m, write_ascii=False, write_vertex_colors=True,
                                      write_vertex_normals=True):
        raise OSError(f"{path}: open3d could not write the mesh")


def check_mesh_path(path: str | os.PathLike) -> None:
    if Path(path).suffix.lower() != ".ply":
        raise InputError(f"{path}: the mesh is written as PLY; give a .ply path")


def write_mesh(path: str | os.PathLike, p: Params, sigma: float = 2.0) -> Path:
    """:func:`write_ply`, whole or not at all (pymodel.apps.io.Outputs)."""
    from .io import Outputs

    check_mesh_path(path)
    with Outputs([path]) as out:
        out.file(path, lambda tmp: write_ply(tmp, p, sigma))
        out.commit()
    return Path(path)


UP_AXES = ("x", "y", "z", "-x", "-y", "-z")


def up_vector(up: str) -> np.ndarray:
    """'z' (the room scene), 'y' (the Stanford bunny), '-y' (a camera frame: TUM's y points down)..."""
    if up not in UP_AXES:
        raise InputError(f"up must be one of {', '.join(UP_AXES)}, got {up!r}")
    v = np.zeros(3)
    v["xyz".index(up[-1])] = -1.0 if up.startswith("-") else 1.0
    return v


def _camera(m, points: np.ndarray | None, up: str):
    """Centre, eye and up of a view from above one corner, framing the map (and the cloud)."""
    lo, hi = np.asarray(m.get_min_bound()), np.asarray(m.get_max_bound())
    if points is not None:
        lo, hi = np.minimum(lo, points.min(axis=0)), np.maximum(hi, points.max(axis=0))
    centre = (lo + hi) / 2
    extent = float(np.linalg.norm(hi - lo)) or 1.0
    u = up_vector(up)
    a, b = (np.eye(3)[i] for i in range(3) if u[i] == 0)
    d = -1.0 * a + 1.4 * b + 1.1 * u
    return centre, centre + d / np.linalg.norm(d) * extent * 1.1, u


def render_png(path: str | os.PathLike, p: Params, points: np.ndarray | None = None, sigma: float = 2.0,
               size: tuple[int, int] = (1280, 960), max_points: int = 200_000, up: str = "z") -> Path:
    """An offscreen rendering of the ellipsoids (and the cloud, grey, if given) to a PNG; ``up``: the
    axis drawn upwards."""
    up_vector(up)
    import open3d as o3d
    from open3d.visualization import rendering

    from .io import quiet_native

    m = ellipsoids(p, sigma)
    with quiet_native():  # Filament and Vulkan print their start-up to the process's stdout
        r = rendering.OffscreenRenderer(*size)
    lit = rendering.MaterialRecord()
    lit.shader = "defaultLit"
    r.scene.add_geometry("map", m, lit)
    if points is not None:
        pts = np.asarray(points, np.float64)
        pts = pts[:: max(1, pts.shape[0] // max_points)]
        pc = _grey_cloud(pts)
        unlit = rendering.MaterialRecord()
        unlit.shader = "defaultUnlit"
        unlit.point_size = 2.0
        r.scene.add_geometry("points", pc, unlit)
    r.scene.set_background([1.0, 1.0, 1.0, 1.0])
    r.scene.view.set_post_processing(False)
    # no shadow maps: on the software renderer (llvmpipe) they cost minutes on a scene metres wide
    r.scene.set_lighting(rendering.Open3DScene.LightingProfile.NO_SHADOWS, np.array([0.577, -0.577, -0.577]))
    centre, eye, upv = _camera(m, None if points is None else np.asarray(points), up)
    r.setup_camera(45.0, centre, eye, upv)
    with quiet_native():
        img = r.render_to_image()
    path = Path(path)
    if not o3d.io.write_image(str(path), img):
        raise OSError(f"{path}: open3d could not write the image")
    return path


def _grey_cloud(points):
    """The cloud drawn under the ellipsoids (render and window alike)."""
    import open3d as o3d

    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, np.float64)))
    pc.paint_uniform_color([0.35, 0.35, 0.35])
    return pc


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def show(p: Params, points: np.ndarray | None = None, sigma: float = 2.0) -> None:
    """An open3d window with the ellipsoids (and the cloud); returns when it is closed."""
    import open3d as o3d

    geoms = [ellipsoids(p, sigma)]
    if points is not None:
        pc = _grey_cloud(points)
        geoms.append(pc)
    o3d.visualization.draw_geometries(geoms, window_name="GAME map")
