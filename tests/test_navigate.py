"""GMM navigation: the field's gradient, the planner on an easy scene, the command."""

from __future__ import annotations

import json

import numpy as np

from pymodel import cli
from pymodel.apps import navigate as nv
from pymodel.core import float_ref


def _field(goal=(9.0, 3.0)):
    pts = nv.nav_scene(6000, seed=1)
    m = float_ref.fit(pts, 24, 5, 8, track_ll=False).params
    return nv.Field(m.pi, m.mu, m.var, goal)


def test_gradient_matches_finite_differences(rng):
    f = _field()
    xy = rng.uniform([0.5, 0.5], [9.5, 5.5], size=(20, 2))
    h = 1e-6
    num = np.stack([(f.potential(xy + [h, 0]) - f.potential(xy - [h, 0])) / (2 * h),
                    (f.potential(xy + [0, h]) - f.potential(xy - [0, h])) / (2 * h)], axis=1)
    assert np.allclose(f.grad(xy), num, rtol=1e-5, atol=1e-6)


def test_planner_reaches_the_goal_in_an_easy_case():
    f = _field(goal=(4.0, 4.5))
    r = nv.plan(f, start=(1.0, 4.5), goal=(4.0, 4.5))  # open floor between the first obstacle and the wall
    assert r.success and r.reached
    assert r.length < 1.3 * 3.0
    assert r.clearance >= nv.SAFE_CLEARANCE


def test_clearance_geometry():
    assert np.isclose(nv.clearance(np.array([[1.0, 3.0]]))[0], 1.0)  # 1 m from the left wall
    assert nv.clearance(np.array([[2.9, 2.5]]))[0] == 0.0  # inside an obstacle


def test_navigate_quick(tmp_path, capsys):
    assert cli.main(["navigate", "--quick", "--out-dir", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "navigate.json").read_text())
    assert set(res["paths"]) == {"exp1", "exp3", "exp5"}
    for p in res["paths"].values():
        assert p["length_m"] > 0 and len(p["xy"]) > 10
    assert (tmp_path / "navigate.png").read_bytes()[:4] == b"\x89PNG"
    assert "| exp5 |" in capsys.readouterr().out
