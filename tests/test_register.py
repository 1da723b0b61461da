"""D2D registration: analytic gradient, recovery of known transforms, the CLI, Table I (quick)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pymodel import cli
from pymodel.apps import experiments, io, register, scenes
from pymodel.core import float_ref
from pymodel.core.update import Params


def _rand_mixture(rng, k):
    a = rng.normal(size=(k, 3, 3))
    cov = a @ a.transpose(0, 2, 1) * 0.1 + 0.05 * np.eye(3)
    w = rng.uniform(0.5, 1.5, k)
    return register.Mixture(w / w.sum(), rng.normal(size=(k, 3)), cov)


def test_gradient_matches_finite_differences(rng):
    tgt, src = _rand_mixture(rng, 6), _rand_mixture(rng, 5)
    for _ in range(3):
        x = np.concatenate([rng.normal(size=3) * 0.6, rng.normal(size=3) * 0.3])
        _, g = register.objective(x, tgt, src)
        num = np.zeros(6)
        for i in range(6):
            e = np.zeros(6)
            e[i] = 1e-6
            num[i] = (register.objective(x + e, tgt, src)[0] - register.objective(x - e, tgt, src)[0]) / 2e-6
        assert np.allclose(g, num, rtol=1e-5, atol=1e-7 * np.abs(num).max())


def test_left_jacobian_small_and_large_angles():
    from scipy.spatial.transform import Rotation

    for w in (np.array([1e-10, 0, 0]), np.array([0.3, -1.2, 0.8])):
        dw = np.array([1e-7, -2e-7, 1.5e-7])
        R1 = Rotation.from_rotvec(w + dw).as_matrix()
        R0 = Rotation.from_rotvec(w).as_matrix()
        delta = Rotation.from_matrix(R1 @ R0.T).as_rotvec()
        assert np.allclose(delta, register.left_jacobian(w) @ dw, rtol=1e-5, atol=1e-14)


@pytest.fixture(scope="module")
def blob_map():
    b = scenes.blobs(k=10, n=6000, seed=2, spread=4.0)
    return float_ref.fit(b.points, 10).params


@pytest.mark.parametrize("deg,t", [(10.0, 0.1), (25.0, 0.5)])
def test_recovers_known_transform_of_a_copy(blob_map, rng, deg, t):
    T = experiments.random_transform(rng, deg, t)
    src = register.Mixture.from_params(blob_map)
    r = register.register(src, src.transformed(T))
    assert r.success
    assert register.rotation_error_deg(r.T, T) < 1e-3
    assert register.translation_error(r.T, T) < 1e-5
    assert abs(r.score - 1.0) < 1e-6


def test_errors_are_geodesic():
    T = np.eye(4)
    T2 = experiments.random_transform(np.random.default_rng(0), 0, 0)
    assert register.rotation_error_deg(T, T2) == 0
    T2[:3, :3] = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    T2[:3, 3] = [0.003, 0.004, 0]
    assert np.isclose(register.rotation_error_deg(T, T2), 90.0)
    assert np.isclose(register.translation_error(T, T2), 0.005)


def test_cli_register(tmp_path, capsys, blob_map):
    T = experiments.random_transform(np.random.default_rng(3), 12, 0.2)
    a, b = tmp_path / "a.gmm", tmp_path / "b.gmm"
    io.write_gmm(a, blob_map)
    moved = Params(blob_map.pi, blob_map.mu @ T[:3, :3].T + T[:3, 3], blob_map.var)  # means only
    io.write_gmm(b, moved)
    assert cli.main(["register", str(a), str(b), "--out", str(tmp_path / "T.txt")]) == 0
    out = capsys.readouterr().out
    assert "score" in out
    got = np.loadtxt(tmp_path / "T.txt")
    assert register.translation_error(got, T) < 0.05 and register.rotation_error_deg(got, T) < 5
    # a start far from the answer still converges in this easy case, and a bad init file is refused
    (tmp_path / "bad.txt").write_text("1 2 3\n")
    assert cli.main(["register", str(a), str(b), "--init", str(tmp_path / "bad.txt")]) == 2
    assert "4 rows of 4" in capsys.readouterr().err


def test_full_covariance_maps_are_read_for_registration_only(tmp_path):
    path = tmp_path / "full.gmm"
    path.write_text("0,0,0, 1,0.5,0, 0.5,1,0, 0,0,1, 1\n")
    with pytest.raises(io.InputError, match="full covariances"):
        io.read_gmm(path)
    m = register.Mixture.from_file(path)
    assert m.cov[0, 0, 1] == 0.5


def test_table1_quick(tmp_path, capsys, shared_data):
    if not (shared_data / "stanford_bunny" / "reconstruction" / "bun_zipper.ply").exists():
        pytest.skip("the Stanford Bunny is not in ../shared/data")
    rc = cli.main(["table1", "--quick", "--jobs", "1", "--presets", "exp1,exp5", "--out-dir", str(tmp_path)])
    assert rc == 0
    res = json.loads((tmp_path / "table1.json").read_text())
    assert set(res["summary"]) == {"exp1", "exp5"}
    for s in res["summary"].values():
        assert s["n"] == 2 and np.isfinite(s["rot_mean"]) and s["rot_mean"] < 15
    assert "scan_pair" in res
    assert (tmp_path / "table1.png").read_bytes()[:4] == b"\x89PNG"
    assert "| exp5 |" in capsys.readouterr().out


def test_odometry_quick(tmp_path, capsys, shared_data):
    tum = shared_data / "tum_rgbd" / "fr3_long_office_household"
    if not (tum / "groundtruth.txt").exists():
        pytest.skip("TUM fr3/long_office_household is not in ../shared/data")
    assert cli.main(["odometry", "--quick", "--out-dir", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "odometry.json").read_text())
    assert set(res["runs"]) == {"float-kmeans", "float-random", "exp3-kmeans", "exp5-kmeans", "float-stream",
                                "exp5-stream"}
    for r in res["runs"].values():
        assert len(r["rel_trans_mm"]) == 2 and np.all(np.isfinite(r["rel_trans_mm"]))
        assert len(r["passes"]) == 3 and len(r["step_ratio"]) == 2
    stream = res["runs"]["exp5-stream"]["passes"]
    assert stream[0] <= 8 and all(p <= 5 for p in stream[1:])  # a cold start, then warm EM (--quick: 3 + 5)
    assert (tmp_path / "odometry.png").read_bytes()[:4] == b"\x89PNG"


def test_groundtruth_frames(shared_data):
    from pymodel.apps import odometry

    tum = shared_data / "tum_rgbd" / "fr3_long_office_household"
    if not (tum / "groundtruth.txt").exists():
        pytest.skip("TUM fr3/long_office_household is not in ../shared/data")
    frames = odometry.frames_with_gt(tum)
    assert len(frames) == 15  # SOURCE.md: frames 3-16 and frame 17 have ground truth within 5 ms
    first = frames[0][2]
    assert np.allclose(first[:3, 3], [-0.6832, 2.6909, 1.7373], atol=0.01)
