"""Point-cloud loaders (open3d) and the .gmm format: good files load, bad files fail clearly."""

from __future__ import annotations

import numpy as np
import pytest

from pymodel.apps import io
from pymodel.core.update import Params


def _write_ply(path, pts):
    import open3d as o3d

    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    assert o3d.io.write_point_cloud(str(path), pc, write_ascii=True)


@pytest.mark.parametrize("ext", [".ply", ".pcd"])
def test_roundtrip_cloud(tmp_path, rng, ext):
    pts = rng.normal(size=(500, 3))
    path = tmp_path / f"c{ext}"
    _write_ply(path, pts)
    got = io.load_cloud(path)
    assert got.shape == (500, 3) and np.allclose(got, pts, atol=1e-6)


def test_bad_files(tmp_path):
    with pytest.raises(io.InputError, match="no such file"):
        io.load_cloud(tmp_path / "missing.ply")
    junk = tmp_path / "junk.ply"
    junk.write_text("this is not a ply file\n")
    with pytest.raises(io.InputError, match="not a PLY file"):
        io.load_cloud(junk)
    txt = tmp_path / "points.txt"
    txt.write_text("1 2 3\n")
    with pytest.raises(io.InputError, match="unsupported"):
        io.load_cloud(txt)
    empty = tmp_path / "empty.ply"
    empty.write_text("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                     "property float z\nend_header\n")
    with pytest.raises(io.InputError):
        io.load_cloud(empty)


def test_nan_points_fail_unless_dropped(tmp_path):
    path = tmp_path / "nan.pcd"
    path.write_text("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                    "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1 2 3\nnan nan nan\n4 5 6\n")
    with pytest.raises(io.InputError, match="NaN"):
        io.load_cloud(path)
    assert io.load_cloud(path, drop_invalid=True).shape == (2, 3)
    with pytest.raises(io.InputError, match="N = 0"):
        io.check_points(np.zeros((0, 3)))


def test_voxel_downsample_to_target(room_small):
    out = io.voxel_downsample_to(room_small, 5000)
    assert abs(out.shape[0] - 5000) <= 0.02 * 5000
    assert io.voxel_downsample_to(room_small, 10**7) is not None


def test_depth_png_to_cloud(tmp_path):
    import open3d as o3d

    depth = np.full((48, 64), 10000, dtype=np.uint16)  # 2 m at scale 5000
    depth[:5, :5] = 0  # no data
    path = tmp_path / "d.png"
    assert o3d.io.write_image(str(path), o3d.geometry.Image(depth))
    pts = io.depth_to_cloud(path, fx=50.0, fy=50.0, cx=31.5, cy=23.5, depth_scale=5000.0)
    assert pts.shape == (48 * 64 - 25, 3)
    assert np.allclose(pts[:, 2], 2.0)


def test_real_tum_frame(shared_data):
    root = shared_data / "tum_rgbd" / "fr3_long_office_household"
    cam = io.read_tum_camera(root / "camera.txt")
    assert (cam["fx"], cam["depth_scale"]) == (535.4, 5000.0)
    first = sorted((root / "depth").glob("*.png"))[0]
    pts = io.depth_to_cloud(first, cam["fx"], cam["fy"], cam["cx"], cam["cy"], cam["depth_scale"])
    assert 240_000 < pts.shape[0] < 260_000  # SOURCE.md: 248,232-255,299 valid pixels per frame
    assert 1.4 < pts[:, 2].min() and pts[:, 2].max() < 10.0


def test_gmm_roundtrip_and_bad_gmm(tmp_path):
    p = Params(pi=np.array([0.25, 0.75]), mu=np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]]),
               var=np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]))
    path = tmp_path / "m.gmm"
    io.write_gmm(path, p)
    rows = np.loadtxt(path, delimiter=",")
    assert rows.shape == (2, 13) and rows[0, 3] == 0.1 and rows[0, 7] == 0.2 and rows[0, 4] == 0.0
    q = io.read_gmm(path)
    assert np.allclose(q.pi, p.pi) and np.allclose(q.mu, p.mu) and np.allclose(q.var, p.var)
    bad = tmp_path / "bad.gmm"
    bad.write_text("1,2,3\n")
    with pytest.raises(io.InputError, match="13 values"):
        io.read_gmm(bad)


def test_written_files_get_the_usual_mode(tmp_path):
    import os
    import stat

    path = tmp_path / "m.gmm"
    io.write_gmm(path, Params(pi=np.array([1.0]), mu=np.zeros((1, 3)), var=np.ones((1, 3))))
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
