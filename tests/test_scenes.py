"""Synthetic scenes are deterministic and look like what they claim to be."""

from __future__ import annotations

import numpy as np

from pymodel.apps import scenes


def test_room_is_deterministic_and_in_the_room():
    a = scenes.depth_camera_room(seed=3, stride=4)
    b = scenes.depth_camera_room(seed=3, stride=4)
    assert np.array_equal(a, b)
    assert a.shape[0] > 0.9 * (640 // 4) * (480 // 4)  # a closed room: nearly every ray hits
    inside = np.all((a > scenes.ROOM_LO - 0.1) & (a < scenes.ROOM_HI + 0.1), axis=1)
    assert inside.mean() > 0.99  # depth noise grows with range squared: far walls spread
    # the floor (z ~ 0) and at least one box top are seen
    assert np.mean(np.abs(a[:, 2]) < 0.02) > 0.05
    assert np.any(np.abs(a[:, 2] - 0.75) < 0.01)


def test_default_room_size():
    pts = scenes.room()
    assert abs(pts.shape[0] - 90_000) <= 0.02 * 90_000


def test_blobs_truth():
    b = scenes.blobs(k=5, n=5000, seed=1)
    for k in range(5):
        sel = b.points[b.labels == k]
        assert np.allclose(sel.mean(0), b.truth.mu[k], atol=4 * np.sqrt(b.truth.var[k].max() / len(sel)) + 1e-3)
    assert abs(b.truth.pi.sum() - 1) < 1e-12
