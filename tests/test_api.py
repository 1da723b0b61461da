"""The Python API (pymodel.api: fit -> GaussianMap), the README's examples as doctests, and the 3-D
outputs: `--mesh` PLY (read back and checked against the map), `game view`'s offscreen PNG."""

from __future__ import annotations

import doctest
import json

import numpy as np
import pytest

import pymodel
from pymodel import api, cli
from pymodel.apps import mesh, scenes
from pymodel.core import fixed, float_ref
from pymodel.core.errors import InputError
from pymodel.paths import REPO


@pytest.fixture(scope="module")
def blobs():
    return scenes.blobs(k=4, n=3000, seed=3)


def test_module_doctests():
    r = doctest.testmod(api, optionflags=doctest.ELLIPSIS)
    assert r.attempted > 5 and r.failed == 0


def test_readme_doctests(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples write files
    r = doctest.testfile(str(REPO / "README.md"), module_relative=False, optionflags=doctest.ELLIPSIS)
    assert r.attempted >= 8 and r.failed == 0


def test_import_from_package():
    from pymodel import GaussianMap, fit

    assert fit is api.fit and GaussianMap is api.GaussianMap
    with pytest.raises(AttributeError):
        pymodel.no_such_name  # noqa: B018


@pytest.mark.parametrize("backend", ["float", "fixed"])
def test_fit_is_the_models_fit(blobs, backend):
    """The API adds nothing to the numbers: the same map, bit for bit, as the model's own fit."""
    m = api.fit(blobs.points, 4, backend=backend, km_iters=5, em_iters=8)
    ref = (float_ref.fit(blobs.points, 4, 5, 8, track_ll=False) if backend == "float"
           else fixed.fit(blobs.points, 4, "exp5", 5, 8, track_ll=False))
    for a, b in ((m.weights, ref.params.pi), (m.means, ref.params.mu), (m.covariances, ref.params.var)):
        assert np.array_equal(a, b)
    assert m.report["backend"] == backend and m.report["k"] == 4 and m.report["input"] == "array"


def test_sklearn_agrees(blobs):
    m = api.fit(blobs.points, 4, km_iters=5, em_iters=10)
    gm = m.to_sklearn()
    x = blobs.points[:500]
    np.testing.assert_allclose(gm.score_samples(x), m.score_samples(x), rtol=1e-10, atol=1e-10)
    assert np.array_equal(gm.predict(x), m.predict(x))
    np.testing.assert_allclose(gm.score(x), m.log_likelihood(x), rtol=1e-10)
    assert abs(m.log_likelihood(blobs.points) - m.report["final_loglik"]) < 1e-9
    xs, lab = m.sample(20000, seed=0)
    # the draws follow the map: their component shares are the weights (4 standard errors)
    share = np.bincount(lab, minlength=4) / 20000
    assert np.all(np.abs(share - m.weights) < 4 * np.sqrt(m.weights * (1 - m.weights) / 20000) + 1e-12)
    for c in range(4):
        sel = xs[lab == c]
        np.testing.assert_allclose(sel.mean(axis=0), m.means[c], atol=5 * np.sqrt(m.covariances[c].max() / len(sel)))


def test_save_load_roundtrip(tmp_path, blobs):
    m = api.fit(blobs.points, 4, km_iters=3, em_iters=3)
    back = api.GaussianMap.load(m.save(tmp_path / "m.gmm"))
    np.testing.assert_allclose(back.means, m.means, rtol=1e-8)
    np.testing.assert_allclose(back.covariances, m.covariances, rtol=1e-8)
    np.testing.assert_allclose(back.weights, m.weights, rtol=1e-8)


def test_fit_from_a_file(tmp_path, blobs):
    path = tmp_path / "c.xyz"
    np.savetxt(path, blobs.points)
    m = api.fit(path, 4, km_iters=3, em_iters=3, backend="float")
    assert m.report["input"] == str(path) and m.report["n_points"] == blobs.points.shape[0]


def test_bad_input_is_a_clear_error(tmp_path, blobs):
    with pytest.raises(InputError, match="k must be in"):
        api.fit(blobs.points, 0)
    with pytest.raises(InputError, match="NaN or inf"):
        api.fit(np.array([[0.0, 0.0, np.nan]] * 10), 2)
    with pytest.raises(InputError, match="no such file"):
        api.fit(tmp_path / "missing.ply", 2)
    with pytest.raises(InputError, match="backend"):
        api.fit(blobs.points, 2, backend="gpu")
    with pytest.raises(ValueError, match="positive"):
        api.GaussianMap(np.ones(1), np.zeros((1, 3)), np.zeros((1, 3)))


def test_mesh_ply_matches_the_map(tmp_path, blobs):
    """Read the PLY back with open3d: one ellipsoid per live component, each vertex on the surface
    sum ((v - mu) / (s sigma))^2 = 1, coloured by weight."""
    import open3d as o3d

    m = api.fit(blobs.points, 6, km_iters=5, em_iters=10)
    p = m.params
    p.pi[2] = 0.0  # an empty component is left out
    path = mesh.write_mesh(tmp_path / "m.ply", p, sigma=2.0)
    r = o3d.io.read_triangle_mesh(str(path))
    v, t, col = np.asarray(r.vertices), np.asarray(r.triangles), np.asarray(r.vertex_colors)
    live = np.nonzero(p.pi > 0)[0]
    v0, t0 = mesh._unit_sphere()
    per = v0.shape[0]
    assert v.shape[0] == per * live.size and t.shape[0] == t0.shape[0] * live.size and r.has_vertex_colors()
    for j, c in enumerate(live):
        u = (v[j * per:(j + 1) * per] - p.mu[c]) / (2.0 * np.sqrt(p.var[c]))
        np.testing.assert_allclose((u * u).sum(axis=1), 1.0, rtol=1e-5)
    heaviest = int(np.argmax(p.pi[live]))
    np.testing.assert_allclose(col[heaviest * per], mesh.weight_colours(np.array([1.0]))[0], atol=1 / 255)
    with pytest.raises(InputError, match="PLY"):
        mesh.write_mesh(tmp_path / "m.obj", p)


def test_cli_fit_mesh_and_view(tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    g, ply = tmp_path / "m.gmm", tmp_path / "m.ply"
    assert cli.main(["fit", "--scene", "blobs", "--k", "8", "--km-iters", "3", "--em-iters", "3", "--out", str(g),
                     "--mesh", str(ply), "--quiet"]) == 0
    assert g.is_file() and ply.is_file()
    pts = tmp_path / "pts.xyz"
    np.savetxt(pts, scenes.blobs(k=8, n=2000).points)
    assert cli.main(["view", str(g), str(pts), "--size", "320x240"]) == 0  # no display: the PNG beside the map
    png = g.with_suffix(".png")
    import open3d as o3d

    img = np.asarray(o3d.io.read_image(str(png)))
    assert img.shape[:2] == (240, 320) and img.std() > 5  # something was drawn on the background
    # a bad mesh path is refused before the work; nothing is written
    assert cli.main(["fit", "--scene", "blobs", "--k", "8", "--mesh", str(tmp_path / "x.txt"),
                     "--out", str(tmp_path / "x.gmm"), "--quiet"]) == 2
    assert not (tmp_path / "x.gmm").exists()
    assert cli.main(["view", str(g), "--up", "w"]) == 2
    assert cli.main(["view", str(tmp_path / "none.gmm")]) == 2


def test_tol_without_value_before_the_input(tmp_path):
    pts = tmp_path / "c.xyz"
    np.savetxt(pts, scenes.blobs(k=4, n=1000).points)
    rep = tmp_path / "r.json"
    assert cli.main(["fit", "--tol", str(pts), "--k", "4", "--backend", "float", "--report", str(rep), "--quiet"]) == 0
    assert json.loads(rep.read_text())["tol"] == 0.01
