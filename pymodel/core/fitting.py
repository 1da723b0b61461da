"""One map from a cloud with either model: the float reference (exp1) or the bit-exact fixed-point
model (exp2..exp6). The applications (Table I, odometry, navigation) all build their maps here."""

from __future__ import annotations

import numpy as np

from . import fixed, float_ref, spec
from .update import Params


def fit_map(points: np.ndarray, k: int, preset_name: str, km_iters: int = 10, em_iters: int = 25,
            init: str = "interval", seed: int = 0) -> Params:
    """A map in metres: pi (K,), mu (K, 3), var (K, 3), after ``km_iters`` K-means and ``em_iters``
    EM passes of Algorithm 3 (``init``/``seed``: float_ref.initial_params)."""
    if spec.preset(preset_name).is_float:
        return float_ref.fit(points, k, km_iters, em_iters, track_ll=False, init=init, seed=seed).params
    return fixed.fit(points, k, preset_name, km_iters, em_iters, track_ll=False, init=init, seed=seed).params
