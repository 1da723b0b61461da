"""The convergence stop (pymodel.core.converge), warm starts, and `game stream`
(pymodel.apps.stream): the parameter change against hand-computed values, the schedule's stops,
the exactness of a K-means stop on repeated means, warm starts on the models and on the RTL (a
co-simulated stream equals the model's, map for map), re-seeding, frame lists, the report and
the frame rate from cycles."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pymodel import cli, mapping
from pymodel.apps import scenes, stream
from pymodel.apps.io import read_tum_camera
from pymodel.core import converge, fixed, float_ref
from pymodel.core.errors import InputError
from pymodel.core.update import Params
from pymodel.hw import cosim
from pymodel.hw.jobdir import JobDir


def _params(k=3):
    rng = np.random.default_rng(1)
    return Params(pi=np.full(k, 1.0 / k), mu=rng.normal(size=(k, 3)), var=rng.uniform(0.5, 2.0, (k, 3)))


# ------------------------------------------------------------------ the parameter change
def test_change_of_identical_parameters_is_zero():
    p = _params()
    assert converge.param_change(p, p.copy()) == 0.0


def test_change_is_the_largest_of_mean_sigma_and_weight_terms():
    p = _params()
    q = p.copy()
    q.mu[1, 2] += 0.3 * np.sqrt(q.var[1, 2])  # 0.3 sigma
    q.var[2, 0] *= np.exp(2 * 0.2)  # ln sigma moves by 0.2
    c, live = converge.component_change(p, q)
    np.testing.assert_allclose(c, [0.0, 0.3, 0.2])
    assert live.all()
    assert converge.param_change(p, q, "max") == pytest.approx(0.3)
    assert converge.param_change(p, q, "weighted") == pytest.approx((0.3 + 0.2) / 3)
    r = p.copy()
    r.pi = np.array([0.5, 0.25, 0.25])  # 1/3 -> 1/2: |d pi| / max = 1/3
    assert converge.param_change(p, r, "max") == pytest.approx(1 / 3)


def test_a_component_born_or_dead_is_an_unbounded_change():
    p = _params()
    q = p.copy()
    q.pi = np.array([0.5, 0.5, 0.0])
    assert converge.param_change(p, q) == float("inf")
    both_dead = Params(pi=np.zeros(3), mu=p.mu, var=p.var)
    assert converge.param_change(both_dead, both_dead.copy()) == 0.0


def test_bad_tol_is_refused():
    with pytest.raises(ValueError, match="tol"):
        converge.Schedule(1, 1, tol=0.0)
    with pytest.raises(ValueError, match="aggregate"):
        converge.param_change(_params(), _params(), "mean")


# ------------------------------------------------------------------ the schedule
def test_without_tol_every_pass_runs():
    s = converge.Schedule(2, 3)
    p = _params()
    algs = []
    for alg in s:
        algs.append(alg)
        s.after(alg, p, p)
        s.repeated()  # ignored without tol
    assert algs == ["km", "km", "em", "em", "em"] and s.stopped == converge.SCHEDULE


def test_with_tol_kmeans_moves_on_when_repeated_and_em_stops_when_small():
    s = converge.Schedule(5, 5, tol=0.05)
    p = _params()
    far = p.copy()
    far.mu += 1.0
    algs = []
    for alg in s:
        algs.append(alg)
        if alg == "km":
            s.after(alg, p, far)  # large change: K-means goes on ...
            if len(algs) == 2:
                s.repeated()  # ... until the next means equal these
        else:
            s.after(alg, p, far if len(algs) < 4 else p)
    assert algs == ["km", "km", "em", "em"]
    assert s.summary() == {"km_passes": 2, "em_passes": 2, "km_settled": True, "stopped": converge.CONVERGED,
                           "tol": 0.05}


def test_fixed_kmeans_stop_on_repeated_means_is_exact():
    """A tol far below any real change: only the exact signal (mean codes repeat) ends K-means, and
    the map is the full schedule's, bit for bit."""
    b = scenes.blobs(k=4, n=3000, seed=2)
    full = fixed.fit(b.points, 4, "exp5", 30, 0, track_ll=False)
    short = fixed.fit(b.points, 4, "exp5", 30, 0, tol=1e-12, track_ll=False)
    assert short.stop["km_settled"] and len(short.algs) < 30
    np.testing.assert_array_equal(short.params.mu, full.params.mu)
    np.testing.assert_array_equal(short.params.var, full.params.var)


def test_fixed_em_stops_on_a_repeated_block_or_a_small_change():
    b = scenes.blobs(k=4, n=3000, seed=2)
    res = fixed.fit(b.points, 4, "exp5", 10, 60, tol=converge.DEFAULT_TOL, track_ll=False)
    assert res.stop["stopped"] in (converge.CONVERGED, converge.REPEATED)
    assert res.algs.count("em") < 60
    assert len(res.change) == len(res.algs)
    if res.stop["stopped"] == converge.CONVERGED:
        assert res.change[-1] < converge.DEFAULT_TOL


def test_float_stop_reaches_the_long_run():
    b = scenes.blobs(k=4, n=4000, seed=3)
    long = float_ref.fit(b.points, 4, 10, 100, track_ll=False)
    short = float_ref.fit(b.points, 4, 10, 100, tol=converge.DEFAULT_TOL, track_ll=False)
    assert short.stop["stopped"] == converge.CONVERGED and len(short.algs) < len(long.algs)
    assert float_ref.loglik(b.points, short.params) == pytest.approx(float_ref.loglik(b.points, long.params), abs=0.01)


# ------------------------------------------------------------------ warm starts
@pytest.mark.parametrize("backend", ["float", "fixed"])
def test_a_warm_start_from_the_converged_map_stops_at_once(backend):
    b = scenes.blobs(k=4, n=4000, seed=4)
    fit = (lambda **kw: float_ref.fit(b.points, 4, track_ll=False, **kw)) if backend == "float" else \
        (lambda **kw: fixed.fit(b.points, 4, "exp5", track_ll=False, **kw))
    cold = fit(km_iters=10, em_iters=60, tol=1e-3)
    warm = fit(km_iters=0, em_iters=60, tol=converge.DEFAULT_TOL, start=cold.params)
    assert warm.algs[0] == "em" and len(warm.algs) <= 3
    assert float_ref.loglik(b.points, warm.params) == pytest.approx(float_ref.loglik(b.points, cold.params), abs=0.005)


def test_warm_start_must_have_k_components():
    b = scenes.blobs(k=4, n=1000, seed=4)
    with pytest.raises(ValueError, match="components"):
        fixed.fit(b.points, 3, "exp5", 0, 2, start=_params(4))


def test_reseed_puts_dead_components_on_the_new_points():
    p = _params(4)
    p.pi = np.array([0.5, 0.0, 0.5, 0.0])
    pts = np.arange(30, dtype=np.float64).reshape(10, 3)
    q, n = stream.reseed(p, pts)
    assert n == 2
    np.testing.assert_array_equal(q.mu[[1, 3]], pts[[2, 7]])  # floor((r + 1/2) 10 / 2)
    np.testing.assert_array_equal(q.mu[[0, 2]], p.mu[[0, 2]])
    np.testing.assert_allclose(q.var[1], np.median(p.var[[0, 2]], axis=0))
    assert q.pi.sum() == pytest.approx(1.0) and np.all(q.pi > 0)
    same, none = stream.reseed(q, pts)
    assert none == 0 and np.array_equal(same.mu, q.mu)


def test_jobdir_carries_the_warm_start(tmp_path):
    job = JobDir(tmp_path)
    assert job.read_start() is None
    p = _params()
    job.write_job({}, np.zeros((2, 3)), p)
    q = job.read_start()
    np.testing.assert_array_equal(q.mu, p.mu)
    np.testing.assert_array_equal(q.pi, p.pi)


# ------------------------------------------------------------------ frames and the command
@pytest.fixture(scope="module")
def tum_root(shared_data):
    root = shared_data / scenes.TUM_FR3
    if not (root / "associations.txt").exists():
        pytest.skip("TUM fr3 not in ../shared/data")
    return root


def test_frames_from_a_folder_and_from_list_files(tum_root, tmp_path):
    folder = stream.list_frames(tum_root / "depth")
    assert [f.name for f in folder] == sorted(f.name for f in folder) and len(folder) >= 3
    assoc = stream.list_frames(tum_root / "associations.txt")
    assert all("depth" in str(f) for f in assoc)
    assert [f.name for f in assoc] == [f.name for f in folder][: len(assoc)]
    lst = tmp_path / "depth.txt"
    lst.write_text(f"# ts depth\n1 {folder[1]}\n2 {folder[0]}\n")
    assert stream.list_frames(lst) == [folder[1], folder[0]]  # file order, not name order
    lst.write_text("1 2 3\n")
    with pytest.raises(InputError, match="expected"):
        stream.list_frames(lst)
    lst.write_text("1 nothing_here.png\n")
    with pytest.raises(InputError, match="do not exist"):
        stream.list_frames(lst)
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no .png"):
        stream.list_frames(tmp_path / "empty")


def _three_frames(tum_root, tmp_path):
    lst = tmp_path / "three.txt"
    frames = stream.list_frames(tum_root / "associations.txt")[:3]
    lst.write_text("".join(f"{i} {f}\n" for i, f in enumerate(frames)))
    return lst


def test_cli_stream_writes_maps_report_and_plot(tum_root, tmp_path):
    lst = _three_frames(tum_root, tmp_path)
    out = tmp_path / "out"
    rc = cli.main(["stream", str(lst), "--camera", str(tum_root / "camera.txt"), "--k", "8", "--n", "1500",
                   "--km-iters", "3", "--em-iters", "8", "--out-dir", str(out), "--quiet"])
    assert rc == 0
    rep = json.loads((out / "stream.json").read_text())
    fr = rep["frames"]
    assert len(fr) == 3 and fr[0]["cold"] and not fr[1]["cold"] and not fr[2]["cold"]
    assert fr[0]["km_passes"] >= 1 and fr[1]["km_passes"] == fr[2]["km_passes"] == 0
    for f in fr:
        assert isinstance(f["passes"], int) and f["passes"] == f["km_passes"] + f["em_passes"]
        assert f["stopped"] in (converge.SCHEDULE, converge.CONVERGED, converge.REPEATED)
        assert np.isfinite(f["loglik"]) and f["cycles_total"] is None
    assert rep["fps"] is None and rep["tol"] == converge.STREAM_TOL and rep["tol_cold"] == converge.DEFAULT_TOL
    assert sorted(p.name for p in out.glob("*.gmm")) == sorted(f["name"].replace(".png", ".gmm") for f in fr)
    assert (out / "stream.png").read_bytes()[:4] == b"\x89PNG"


def test_cli_stream_bad_input_writes_nothing(tum_root, tmp_path):
    out = tmp_path / "out"
    rc = cli.main(["stream", str(tmp_path / "missing"), "--camera", str(tum_root / "camera.txt"), "--k", "8",
                   "--out-dir", str(out)])
    assert rc == 2 and not out.exists()
    lst = _three_frames(tum_root, tmp_path)
    rc = cli.main(["stream", str(lst), "--camera", str(tum_root / "camera.txt"), "--k", "200", "--n", "500",
                   "--out-dir", str(out), "--quiet"])
    assert rc == 2 and (not out.exists() or not any(out.iterdir()))


def test_stream_on_the_rtl_equals_the_model(tum_root, tmp_path):
    """Two frames, the second warm-started, every pass co-simulated (Icarus, K_MAX = 4) and checked;
    the maps equal the model's stream exactly, and the frame rate comes from the measured cycles."""
    frames = stream.list_frames(tum_root / "associations.txt")[:2]
    cam = read_tum_camera(tum_root / "camera.txt")
    clouds = list(stream.frame_clouds(frames, cam, 600))
    s = stream.StreamSettings(k=4, backend="rtl", preset="exp5", km_iters=2, em_iters=4, sim="icarus", k_max=4)
    rtl = mapping.stream(clouds, s)
    model = mapping.stream(clouds, stream.StreamSettings(k=4, backend="fixed", preset="exp5", km_iters=2, em_iters=4))
    for a, b in zip(rtl, model, strict=True):
        assert a.on_rtl and a.mismatches == 0 and len(a.cycles) == a.passes == b.passes
        assert a.stopped == b.stopped
        np.testing.assert_array_equal(a.params.mu, b.params.mu)
        np.testing.assert_array_equal(a.params.var, b.params.var)
    rep = mapping.stream_report(rtl, s, "two frames")
    f = rep["fps"]
    assert f["frames_measured"] == 2 and f["all"]["frames"] == 2 and f["warm"]["frames"] == 1
    total = sum(sum(a.cycles) for a in rtl)
    assert f["all"]["ip_fps"] == pytest.approx(2 * 250e6 / total)


def test_stream_rate_fills_unmeasured_frames_from_the_measured_overhead():
    frames = [{"n_points": 1000, "passes": 2, "cycles": [1000 + 9 * 4 + 60] * 2, "cold": True},
              {"n_points": 1100, "passes": 3, "cycles": [], "cold": False}]
    r = cosim.stream_rate(frames, 4, 250.0)
    assert r["pass_overhead_cycles"] == [60]
    assert r["per_frame"][1]["cycles_total"] == 3 * (1100 + 36 + 60)
    assert r["warm"]["ip_fps"] == pytest.approx(250e6 / (3 * 1196))
    assert cosim.stream_rate([frames[1]], 4) is None


def test_room_walk_is_a_camera_frame_sequence():
    seq = list(scenes.room_walk(3, n_target=2000))
    assert [n for n, _ in seq] == ["room-walk-000", "room-walk-001", "room-walk-002"]
    for _, pts in seq:
        assert abs(pts.shape[0] - 2000) <= 0.1 * 2000
        assert np.all(pts[:, 2] > 0.29)  # depth along the optical axis (the camera sees from 0.3 m)
    assert not np.allclose(seq[0][1].mean(axis=0), seq[2][1].mean(axis=0), atol=1e-3)  # the camera moved


def test_cli_stream_scene_and_its_bad_options(tmp_path):
    out = tmp_path / "o"
    assert cli.main(["stream", "--scene", "room-walk", "--frames", "2", "--k", "4", "--n", "800", "--em-iters", "5",
                     "--km-iters", "2", "--out-dir", str(out), "--quiet"]) == 0
    rep = json.loads((out / "stream.json").read_text())
    assert rep["input"] == "scene:room-walk" and len(rep["frames"]) == 2
    assert cli.main(["stream", "--scene", "room-walk", "--max-depth", "3", "--k", "4", "--out-dir",
                     str(tmp_path / "p")]) == 2
    assert cli.main(["stream", str(tmp_path), "--k", "4", "--out-dir", str(tmp_path / "q")]) == 2  # no --camera


def test_calibrate_stop_study_rows():
    from pymodel.apps import calibrate

    b = scenes.blobs(k=4, n=2000, seed=6)
    r = calibrate.study_stop(b.points, 4, "exp5", km_iters=3, em_iters=10)
    assert len(r["rows"]) == len(calibrate.STOP_TOLS) + 1 + len(calibrate.LL_TOLS)
    for row in r["rows"]:
        assert 1 <= row["passes"] <= 13 and np.isfinite(row["dloglik"])
    assert r["rows"][len(calibrate.STOP_TOLS)]["km_passes"] == 0  # EM alone


def test_cli_fit_tol_alone_takes_the_default(tmp_path):
    rep = tmp_path / "r.json"
    assert cli.main(["fit", "--scene", "blobs", "--n", "3000", "--k", "4", "--em-iters", "60", "--tol",
                     "--report", str(rep), "--quiet"]) == 0
    r = json.loads(rep.read_text())
    assert r["tol"] == converge.DEFAULT_TOL and r["stopped"] in (converge.CONVERGED, converge.REPEATED)
    assert r["passes"]["em"] < 60 and len(r["param_change"]) == len(r["algs"])
    assert cli.main(["fit", "--scene", "blobs", "--n", "3000", "--k", "4", "--tol", "0", "--quiet"]) == 2
