"""The `game` command: fit writes map, report and plot; bad input exits 2 with one line and no output."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from pymodel import cli
from pymodel.apps import io


def run(argv, capsys):
    rc = cli.main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("backend", ["fixed", "float"])
def test_fit_scene_writes_map_report_plot(tmp_path, capsys, backend):
    m, r, p = tmp_path / "m.gmm", tmp_path / "r.json", tmp_path / "m.png"
    rc, out, _ = run(["fit", "--scene", "blobs", "--n", "3000", "--k", "8", "--backend", backend,
                      "--km-iters", "3", "--em-iters", "4", "--out", str(m), "--report", str(r),
                      "--plot", str(p), "--quiet"], capsys)
    assert rc == 0
    rep = json.loads(r.read_text())
    for key in ("backend", "preset", "n_points", "k", "passes", "loglik", "dropped_points", "wall_s"):
        assert key in rep
    assert rep["passes"] == {"km": 3, "em": 4} and len(rep["loglik"]) == 7
    assert rep["n_points"] == 3000 and rep["k"] == 8
    assert rep["preset"] == ("exp5" if backend == "fixed" else "exp1")
    g = io.read_gmm(m)
    assert g.k == 8 and abs(g.pi.sum() - 1) < 1e-6
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fit_file_input(tmp_path, capsys, rng):
    import open3d as o3d

    pts = rng.normal(size=(2000, 3))
    path = tmp_path / "c.ply"
    o3d.io.write_point_cloud(str(path), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)))
    rc, out, _ = run(["fit", str(path), "--k", "4", "--km-iters", "2", "--em-iters", "2",
                      "--out", str(tmp_path / "m.gmm")], capsys)
    assert rc == 0 and "loglik" in out and (tmp_path / "m.gmm").exists()


def _bad_cases(tmp_path):
    empty = tmp_path / "empty.ply"
    empty.write_text("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                     "property float z\nend_header\n")
    junk = tmp_path / "junk.pcd"
    junk.write_text("garbage\n")
    nan = tmp_path / "nan.pcd"
    nan.write_text("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                   "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3\ninf 0 0\n")
    scene = ["--scene", "blobs", "--n", "500"]
    return {
        "missing file": [str(tmp_path / "nope.ply"), "--k", "4"],
        "malformed file": [str(junk), "--k", "4"],
        "N = 0": [str(empty), "--k", "4"],
        "NaN/inf": [str(nan), "--k", "1"],
        "K = 0": scene + ["--k", "0"],
        "K = 129": scene + ["--k", "129"],
        "K > N": scene + ["--k", "100", "--n", "50"],
        "unknown preset": scene + ["--k", "4", "--preset", "exp9"],
        "float preset on fixed": scene + ["--k", "4", "--preset", "exp1"],
        "unknown scene": ["--scene", "mars", "--k", "4"],
        "variance floor 0": scene + ["--k", "4", "--var-floor", "0"],
        "variance floor nan": scene + ["--k", "4", "--var-floor", "nan"],
        "variance floor on rtl": scene + ["--k", "4", "--backend", "rtl", "--var-floor", "1e-4"],
        "depth png without camera": [str(tmp_path / "d.png"), "--k", "4"],
    }


def test_bad_input_one_line_exit_2_no_output(tmp_path, capsys):
    for name, argv in _bad_cases(tmp_path).items():
        if name == "depth png without camera":
            (tmp_path / "d.png").write_bytes(b"")
        out = tmp_path / f"{name}.gmm"
        rep = tmp_path / f"{name}.json"
        rc, _, err = run(["fit", *argv, "--out", str(out), "--report", str(rep), "--quiet"], capsys)
        assert rc == 2, name
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("game: error:"), (name, err)
        assert not out.exists() and not rep.exists(), name
        assert not list(tmp_path.glob(".*.gmm.*")), name  # no temporary left behind


def test_fit_without_map_file_writes_only_the_report(tmp_path, capsys, monkeypatch):
    """The issue's acceptance command has no --out: game fit --scene ... --report r.json."""
    monkeypatch.chdir(tmp_path)
    rc, out, _ = run(["fit", "--scene", "blobs", "--n", "1000", "--k", "4", "--backend", "fixed",
                      "--km-iters", "1", "--em-iters", "1", "--report", "r.json"], capsys)
    assert rc == 0 and sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]
    assert json.loads((tmp_path / "r.json").read_text())["k"] == 4


def test_variance_floor_reaches_update_param(tmp_path, capsys):
    """--var-floor is UpdateParam's floor: no variance of the map falls below it (the default map
    has variances below it)."""
    m, r = tmp_path / "m.gmm", tmp_path / "r.json"
    rc, _, _ = run(["fit", "--scene", "blobs", "--n", "2000", "--k", "4", "--km-iters", "1", "--em-iters", "2",
                    "--out", str(m), "--quiet"], capsys)
    assert rc == 0 and io.read_gmm(m).var.min() < 0.04
    for backend in ("float", "fixed"):
        rc, _, _ = run(["fit", "--scene", "blobs", "--n", "2000", "--k", "4", "--km-iters", "1", "--em-iters", "2",
                        "--backend", backend, "--var-floor", "0.04", "--out", str(m), "--report", str(r), "--quiet"],
                       capsys)
        assert rc == 0
        var = io.read_gmm(m).var
        assert var.min() >= 0.04 * (1 - 1e-9), backend
        assert json.loads(r.read_text())["var_floor_m2"] == [0.04] * 3  # per axis


def test_console_script_exit_status(tmp_path):
    game = [sys.executable, "-m", "pymodel.cli"]
    r = subprocess.run(game + ["fit", "--scene", "blobs", "--k", "129", "--out", str(tmp_path / "x.gmm")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "argument --k: must be in 1..128" in r.stderr
    r = subprocess.run(game + ["spec", "--verilog", "exp5"], capture_output=True, text=True)
    assert r.returncode == 0 and "localparam integer BW_G = 16;" in r.stdout


def test_report_values_are_measured(tmp_path, capsys):
    """The report's log-likelihood is the map's own: recompute it from the written .gmm."""
    from pymodel.apps import scenes
    from pymodel.core import float_ref

    m, r = tmp_path / "m.gmm", tmp_path / "r.json"
    rc, _, _ = run(["fit", "--scene", "blobs", "--n", "2000", "--k", "4", "--km-iters", "2", "--em-iters",
                    "3", "--out", str(m), "--report", str(r), "--quiet"], capsys)
    assert rc == 0
    pts = scenes.load_scene("blobs", n_target=2000)
    ll = float_ref.loglik(pts, io.read_gmm(m))
    assert np.isclose(ll, json.loads(r.read_text())["final_loglik"], atol=1e-6)


def _wide_range_cloud(path):
    """A dense 1 mm cluster beside sparse points spread over 10 km (issue #11's hostile cloud)."""
    rng = np.random.default_rng(7)
    dense = rng.normal(0.0, 0.001, size=(3000, 3))
    far = rng.uniform(-5000.0, 5000.0, size=(60, 3))
    np.savetxt(path, np.vstack([dense, far]), fmt="%.6f")


def test_wide_range_cloud_warns_and_strict_refuses(tmp_path, capsys):
    cloud, m, r = tmp_path / "wide.xyz", tmp_path / "m.gmm", tmp_path / "r.json"
    _wide_range_cloud(cloud)
    args = ["fit", str(cloud), "--k", "8", "--km-iters", "2", "--em-iters", "3", "--out", str(m), "--report", str(r),
            "--quiet"]
    rc, _, err = run(args, capsys)
    assert rc == 0
    lines = [ln for ln in err.splitlines() if ln.startswith("game: warning:")]
    assert any("too coarse" in ln for ln in lines), err
    assert len(lines) == len(json.loads(r.read_text())["warnings"])  # one line each, all in the report
    rep = json.loads(r.read_text())
    assert rep["grid_health"]["crowded_share"] > 0.9 and rep["warnings"]
    m.unlink()
    r.unlink()
    rc, _, err = run([*args, "--strict"], capsys)
    assert rc == 2 and "--strict" in err.splitlines()[-1]
    assert not m.exists() and not r.exists()  # nothing written


def test_real_frame_is_healthy(tmp_path, capsys, shared_data):
    """A TUM depth frame: no warning (0 % crowded, under 1 % dropped), --strict passes."""
    r = tmp_path / "r.json"
    rc, _, err = run(["fit", "--scene", "tum-fr3", "--n", "6000", "--k", "32", "--km-iters", "3", "--em-iters", "5",
                      "--strict", "--report", str(r), "--quiet"], capsys)
    assert rc == 0, err
    rep = json.loads(r.read_text())
    assert rep["warnings"] == [] and rep["grid_health"]["crowded_share"] == 0.0
    assert rep["z_saturated"] == 0 and len(rep["grid"]["fl"]) == 3
