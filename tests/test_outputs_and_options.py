"""What no command may do: write over one of its inputs, replace a symlink with a file, leave a
temporary file behind on SIGTERM or SIGHUP, silently ignore an option that does not apply, or fit
a cloud far from the origin worse than the same cloud at the origin. Each case is run through
`pymodel.cli.main` (exit status, one line on stderr) or the API it calls."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from pymodel import GaussianMap, cli, fit
from pymodel.apps import scenes
from pymodel.core.errors import InputError

FAST = ["--k", "2", "--backend", "float", "--km-iters", "1", "--em-iters", "1", "--quiet"]


def run(argv, capfd):
    rc = cli.main([str(a) for a in argv])
    out, err = capfd.readouterr()
    return rc, out, err


def one_line_error(rc, err, code=2):
    lines = err.strip().splitlines()
    assert rc == code and len(lines) == 1 and lines[0].startswith("game: error:"), (rc, err)
    return lines[0]


@pytest.fixture
def cloud(tmp_path):
    f = tmp_path / "a.ply"
    pts = np.random.default_rng(3).normal(size=(300, 3))
    f.write_text("ply\nformat ascii 1.0\nelement vertex 300\nproperty double x\nproperty double y\n"
                 "property double z\nend_header\n" + "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in pts.tolist()))
    return f


# ------------------------------------------------------------------ outputs never touch inputs
@pytest.mark.parametrize("flag", ["--out", "--report", "--plot", "--mesh"])
def test_an_output_naming_the_input_is_refused_before_any_work(tmp_path, capfd, cloud, flag):
    before = cloud.read_bytes()
    link = tmp_path / "link.ply"
    link.symlink_to(cloud)
    hard = tmp_path / "hard.ply"
    os.link(cloud, hard)
    for spelling in (cloud, tmp_path / "." / "a.ply", link, hard):
        rc, _out, err = run(["fit", cloud, *FAST, flag, spelling], capfd)
        assert "is an input of this command" in one_line_error(rc, err), (flag, spelling)
        assert cloud.read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_register_and_view_refuse_to_overwrite_their_inputs(tmp_path, capfd):
    m = GaussianMap(np.array([0.5, 0.5]), np.array([[0, 0, 0], [1, 0, 0.0]]), np.full((2, 3), 0.01))
    src, tgt = m.save(tmp_path / "s.gmm"), m.save(tmp_path / "t.gmm")
    before = src.read_bytes()
    rc, _o, err = run(["register", src, tgt, "--out", src], capfd)
    assert "is an input" in one_line_error(rc, err) and src.read_bytes() == before
    png = tmp_path / "pic.png"
    png.write_bytes(b"not a cloud, but given as one")
    rc, _o, err = run(["view", src, png, "--png", png], capfd)
    assert "is an input" in one_line_error(rc, err)


def test_stream_never_writes_a_frame_or_into_its_frame_folder(tmp_path, capfd, shared_data):
    import shutil

    tum = shared_data / "tum_rgbd" / "fr3_long_office_household"
    frames = tmp_path / "seq"
    frames.mkdir()
    for f in sorted((tum / "depth").glob("*.png"))[:2]:
        shutil.copyfile(f, frames / f.name)
    cam = tum / "camera.txt"
    first = sorted(frames.glob("*.png"))[0]
    argv = ["stream", frames, "--camera", cam, "--k", 2, "--n", 500, "--backend", "float", "--em-iters", 1,
            "--km-iters", 1, "--quiet"]
    rc, _o, err = run(argv + ["--out-dir", frames], capfd)  # stream.png would be a frame next time
    assert "read it as a depth frame" in one_line_error(rc, err)
    listed = tmp_path / "depth.txt"  # a TUM list: its frames may lie anywhere, and are inputs all the same
    listed.write_text("".join(f"{i}.0 seq/{f.name}\n" for i, f in enumerate(sorted(frames.glob("*.png")))))
    argv[1] = listed
    for out in (["--report", first], ["--plot", listed]):
        rc, _o, err = run(argv + ["--out-dir", tmp_path / "o", *out], capfd)
        assert "is an input" in one_line_error(rc, err), out
    assert sorted(p.name for p in frames.iterdir()) == sorted(p.name for p in (tum / "depth").glob("*.png"))[:2]


def test_an_output_through_a_symlink_is_written_at_its_target(tmp_path, capfd, cloud):
    target = tmp_path / "real" / "map.gmm"
    target.parent.mkdir()
    target.write_text("old\n")
    link = tmp_path / "map.gmm"
    link.symlink_to(target)
    rc, _o, err = run(["fit", cloud, *FAST, "--out", link], capfd)
    assert rc == 0, err
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert GaussianMap.load(target).k == 2


# ------------------------------------------------------------------ signals
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_remove_temporaries_and_exit_128_plus_signal(tmp_path, capfd, cloud, monkeypatch, sig):
    from pymodel.apps import plot

    old_map, old_report = tmp_path / "m.gmm", tmp_path / "r.json"
    old_map.write_text("old map\n")
    old_report.write_text("{}\n")

    def killed_while_plotting(path, *a, **k):
        open(path, "wb").write(b"half a png")
        os.kill(os.getpid(), sig)

    monkeypatch.setattr(plot, "plot_map", killed_while_plotting)
    rc, _o, err = run(["fit", cloud, *FAST, "--out", old_map, "--report", old_report, "--plot", tmp_path / "p.png"],
                      capfd)
    assert f"terminated by {signal.Signals(sig).name}" in one_line_error(rc, err, 128 + sig)
    assert old_map.read_text() == "old map\n" and old_report.read_text() == "{}\n"
    assert not (tmp_path / "p.png").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.ply", "m.gmm", "r.json"]
    assert signal.getsignal(sig) is not cli._raise_terminated  # the handler is main's alone


# ------------------------------------------------------------------ one rule for options
@pytest.mark.parametrize("extra, flag", [
    (["--backend", "float", "--preset", "exp5"], "--preset"),
    (["--camera", "cam.txt"], "--camera"),
    (["--sim", "icarus"], "--sim"),
    (["--k-max", "8"], "--k-max"),
    (["--clock-mhz", "100"], "--clock-mhz"),
    (["--mesh-sigma", "3"], "--mesh-sigma"),
    (["--seed", "3"], "--seed"),
    (["--skip-bad-rows", "--scene", "blobs"], "--skip-bad-rows"),
])
def test_an_option_that_does_not_apply_is_an_error(tmp_path, capfd, cloud, extra, flag):
    src = [] if "--scene" in extra else [cloud]
    rc, _o, err = run(["fit", *src, "--k", "2", "--km-iters", "1", "--em-iters", "1", *extra], capfd)
    assert f"{flag} applies to" in one_line_error(rc, err)


@pytest.mark.parametrize("argv", [
    ["fit", "--scene", "blobs", "--k", "129"], ["fit", "--scene", "blobs", "--k", "2", "--em-iters", "100000"],
    ["fps", "--ks", "0"], ["fps", "--preset", "exp1"], ["spec", "--verilog", "exp1"],
    ["calibrate", "--scene", "blobs", "--n", "500", "--k", "4", "--rstd", "--f-rstd", "99"],
    ["bench", "--n", "10", "--k", "128", "--no-cosim"], ["table1", "--k", "500", "--quick"],
    ["stream", "--scene", "room-walk", "--k", "4", "--rtl-frames", "2", "--out-dir", "x"],
])
def test_bad_arguments_exit_2_not_1(tmp_path, capfd, argv):
    rc, _o, err = run([*argv, *(["--out-dir", tmp_path] if argv[0] == "table1" else [])], capfd)
    one_line_error(rc, err)


def test_the_api_names_its_parameters_and_checks_types():
    pts = scenes.blobs(k=2, n=200, seed=1).points
    for bad, word in ((4.0, "k must be an integer"), (True, "k must be an integer"), (0, "k must be in 1..")):
        with pytest.raises(InputError, match=word):
            fit(pts, bad, backend="float")
    with pytest.raises(InputError, match="^tol must be a positive"):
        fit(pts, 2, tol=-1.0)
    with pytest.raises(InputError, match="^em_iters must be an integer"):
        fit(pts, 2, em_iters=2.5)
    with pytest.raises(InputError, match="^preset exp5 is a fixed-point preset"):
        fit(pts, 2, backend="float", preset="exp5")
    for kw, word in ((dict(n=0), "^n must be >= 1"), (dict(n=5.5), "^n must be an integer"),
                     (dict(max_depth=-1.0), "^max_depth must be"), (dict(drop_invalid="yes"), "^drop_invalid must be")):
        with pytest.raises(InputError, match=word):
            fit(pts, 2, backend="float", **kw)


def test_gmm_weights_are_checked_on_load_and_on_save(tmp_path):
    m = GaussianMap(np.array([0.5, 0.7]), np.zeros((2, 3)), np.ones((2, 3)))
    with pytest.raises(InputError, match="sum to 1.2"):
        m.save(tmp_path / "w.gmm")
    assert not (tmp_path / "w.gmm").exists()
    (tmp_path / "w.gmm").write_text("0,0,0,1,0,0,0,1,0,0,0,1,0.5\n1,0,0,1,0,0,0,1,0,0,0,1,0.7\n")
    with pytest.raises(InputError, match="sum to 1.2"):
        GaussianMap.load(tmp_path / "w.gmm")
    ok = GaussianMap(np.array([0.25, 0.75]), np.zeros((2, 3)), np.ones((2, 3)))
    assert np.allclose(GaussianMap.load(ok.save(tmp_path / "ok.gmm")).weights, ok.weights)


def test_a_png_with_a_valid_signature_and_a_junk_body_is_refused(tmp_path, capfd):
    png = tmp_path / "d.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + b"junk" * 10)
    cam = tmp_path / "cam.txt"
    cam.write_text("525 525 319.5 239.5 5000\n")
    rc, _o, err = run(["fit", png, "--camera", cam, "--k", "2"], capfd)
    assert "not a readable depth image" in one_line_error(rc, err)


def test_blobs_scene_for_every_seed():
    for seed in range(60):
        mu = scenes.blobs(k=8, n=800, seed=seed).truth.mu
        d = np.linalg.norm(mu[:, None] - mu[None], axis=2) + np.eye(8) * 99
        assert d.min() > 2.4, seed


# ------------------------------------------------------------------ far from the origin
@pytest.mark.parametrize("backend", ["float", "fixed"])
def test_a_cloud_far_from_the_origin_fits_as_at_the_origin(backend):
    """cm-scale structure (two planes, 5 mm noise) at survey offsets: the final log-likelihood and
    every variance within 1e-6 (relative) of the same cloud at the origin."""
    rng = np.random.default_rng(0)
    base = np.concatenate([rng.uniform([0, 0, 0], [0.5, 0.5, 0], (2000, 3)),
                           rng.uniform([0, 0, 0], [0.5, 0, 0.3], (2000, 3))]) + rng.normal(0, 0.005, (4000, 3))
    m0 = fit(base, 6, backend=backend, km_iters=5, em_iters=10)
    for off in (1e3, 1e5, 5e5, 1e7):
        o = np.array([off, 0.7 * off, 0.01 * off])
        m = fit(base + o, 6, backend=backend, km_iters=5, em_iters=10)
        ll0, ll = m0.report["final_loglik"], m.report["final_loglik"]
        assert abs(ll / ll0 - 1) < 1e-6, (off, ll, ll0)
        i0, i = np.lexsort(m0.means.T), np.lexsort((m.means - o).T)
        assert np.allclose(m.covariances[i], m0.covariances[i0], rtol=1e-6, atol=0), off
        assert abs(m.log_likelihood(base + o) / ll0 - 1) < 1e-6, off


def test_maps_far_from_the_origin_register_as_at_the_origin():
    """D2D registration of two maps at survey offsets, 4 degrees and 3 cm apart about their centre:
    the transform found carries the source as it does at the origin (before, at 1e3 m BFGS stopped
    at once, a rotation about the origin moving the map by tens of metres, and said it converged)."""
    from pymodel.apps import register

    rng = np.random.default_rng(1)
    pts = np.concatenate([rng.uniform([0, 0, 0], [1, 1, 0], (1500, 3)), rng.uniform([0, 0, 0], [1, 0, 0.6], (1500, 3)),
                          rng.uniform([0, 0, 0], [0, 1, 0.6], (1500, 3))]) + rng.normal(0, 0.005, (4500, 3))
    m = fit(pts, 12, backend="float", km_iters=5, em_iters=10)
    th = np.deg2rad(4.0)
    R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    for off in (0.0, 1e3, 5e5):
        o = np.array([off, 0.7 * off, 0.0])
        tgt = register.Mixture(w=m.weights, mu=m.means + o, cov=np.stack([np.diag(v) for v in m.covariances]))
        c = o + 0.5
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, c - R @ c + np.array([0.03, -0.02, 0.01])
        r = register.register(tgt.transformed(np.linalg.inv(T)), tgt)
        assert r.success and register.rotation_error_deg(r.T, T) < 1e-4, off  # arccos near 1: 1e-4 deg ~ 1e-12
        assert np.linalg.norm(r.T[:3, :3] @ c + r.T[:3, 3] - (T[:3, :3] @ c + T[:3, 3])) < 1e-5, off


def test_register_of_maps_that_do_not_overlap_is_not_a_success(tmp_path, capfd):
    """Extreme but finite maps (covariances of 1e300 and 1e-300 m^2): the densities overflow and the
    score is 0; that is reported as NOT converged (exit 1), with no numpy warning on stderr."""
    (tmp_path / "huge.gmm").write_text("0,0,0,1e300,0,0,0,1e300,0,0,0,1e300,0.5\n"
                                       "1,0,0,1e-300,0,0,0,1e-300,0,0,0,1e-300,0.5\n")
    (tmp_path / "one.gmm").write_text("0,0,0,1,0,0,0,1,0,0,0,1,1\n")
    rc, out, err = run(["register", tmp_path / "huge.gmm", tmp_path / "one.gmm"], capfd)
    assert rc == 1 and "NOT converged" in out and err == "", (rc, out, err)
