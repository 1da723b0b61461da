"""When to stop a frame's passes early: signals the PS has for free, from the statistics of each pass
(docs/numerics.md section 13 has the rules and the measurements behind the default).

The *parameter change* of a pass, from the parameters UpdateParam computed before and after it (no
extra pass over the points, O(K) on the PS): per component live before and after, the largest of
|delta mu| / sigma (per axis), |delta ln sigma| (per axis) and |delta pi| / pi; a component that
was born or died counts as unbounded. The pass's change is the mean of those over the live
components weighted by their weights (:data:`AGGREGATE`; the largest over the components is the
alternative, measured and rejected: a few light components keep moving by 0.05-0.2 sigma per pass
long after the map has settled, so it never stops).

K-means ends (and EM begins) when the change of a K-means pass is below ``tol`` (sigma there is
the cluster's spread from the same statistics), or exactly when UpdateParam returns the means the
pass ran with (the same mean codes on the fixed-point model): then no assignment changed and every
further K-means pass would repeat it. EM stops when the change falls below ``tol``
(:data:`DEFAULT_TOL` unless the user gives one), or, on the fixed-point model and the RTL, exactly
when the parameter block the PS would write next equals the one of the pass just run, so the IP
would return the same statistics again ("repeated").
"""

from __future__ import annotations

import numpy as np

from .update import Params

# EM stops when the parameter change of a pass is below this (docs/numerics.md section 13: the
# curve of passes against log-likelihood on the room, the bunny and TUM frames)
DEFAULT_TOL = 0.01
# a warm-started frame of a stream (pymodel.apps.stream) continues the previous frame's EM: measured on
# the TUM fr3 sequence (docs/results.md, "Streaming"), its maps at this tolerance are no worse than a
# cold full schedule's of the same frame; cold frames of a stream use DEFAULT_TOL
STREAM_TOL = 0.03
AGGREGATES = ("max", "weighted")
AGGREGATE = "weighted"

# why a frame's passes ended (the reports' "stopped")
SCHEDULE, CONVERGED, REPEATED = "schedule", "converged", "repeated"


def component_change(prev: Params, new: Params) -> tuple[np.ndarray, np.ndarray]:
    """(change per component (K,), live mask (K,)): inf where a component was born or died, 0 where
    it is dead before and after. Units cancel: the parameters may be in metres or grid units."""
    live_prev, live_new = prev.pi > 0, new.pi > 0
    both = live_prev & live_new
    out = np.where(live_prev != live_new, np.inf, 0.0)
    if np.any(both):
        v0, v1 = np.maximum(prev.var[both], 1e-300), np.maximum(new.var[both], 1e-300)
        d_mu = np.max(np.abs(new.mu[both] - prev.mu[both]) / np.sqrt(v1), axis=1)
        d_sig = np.max(np.abs(0.5 * np.log(v1 / v0)), axis=1)
        p0, p1 = prev.pi[both], new.pi[both]
        d_pi = np.abs(p1 - p0) / np.maximum(p0, p1)
        out[both] = np.maximum(np.maximum(d_mu, d_sig), d_pi)
    return out, live_new


def param_change(prev: Params, new: Params, aggregate: str = AGGREGATE) -> float:
    """The parameter change of one pass (module docstring): inf if a component was born or died, 0
    when no component is live."""
    if aggregate not in AGGREGATES:
        raise ValueError(f"aggregate must be one of {AGGREGATES}, not {aggregate!r}")
    c, live = component_change(prev, new)
    if np.any(np.isinf(c)):
        return float("inf")
    if not np.any(live):
        return 0.0
    if aggregate == "max":
        return float(c[live].max())
    w = new.pi[live]
    return float(np.sum(w * c[live]) / np.sum(w))


def check_tol(tol: float | None) -> None:
    if tol is not None and not (tol > 0 and np.isfinite(tol)):
        raise ValueError(f"tol must be a positive parameter change, got {tol}")


class Schedule:
    """Algorithm 3's passes: up to ``km_iters`` K-means then up to ``em_iters`` EM passes. Without
    ``tol`` every pass runs (the paper's fixed schedule); with it K-means and EM end when the
    parameter change falls below ``tol`` or the next pass's inputs equal this one's (module
    docstring). Iterate for each pass's algorithm; after each pass call :meth:`after`, then
    :meth:`repeated` if the next pass's inputs equal this one's."""

    def __init__(self, km_iters: int, em_iters: int, tol: float | None = None, aggregate: str | None = None):
        check_tol(tol)
        self.km_iters, self.em_iters, self.tol = km_iters, em_iters, tol
        self.aggregate = aggregate or AGGREGATE
        self.km_done = self.em_done = 0
        self.km_settled = False
        self.stopped: str | None = None
        self.change: float = float("nan")
        self._last: str | None = None

    @property
    def next_alg(self) -> str | None:
        if self.stopped:
            return None
        if self.km_done < self.km_iters and not self.km_settled:
            return "km"
        return "em" if self.em_done < self.em_iters else None

    def __iter__(self):
        while (alg := self.next_alg) is not None:
            yield alg
        if self.stopped is None:
            self.stopped = SCHEDULE

    def after(self, alg: str, prev: Params, new: Params) -> None:
        """Book-keeping after one pass: the parameters before and after it (``change``: the pass's
        parameter change)."""
        self._last = alg
        self.change = param_change(prev, new, self.aggregate)
        small = self.tol is not None and self.change < self.tol
        if alg == "km":
            self.km_done += 1
            self.km_settled = self.km_settled or small
        else:
            self.em_done += 1
            if small:
                self.stopped = CONVERGED
        self._finish()

    def repeated(self) -> None:
        """The next pass would run on the same inputs as the last one (K-means: the same means; EM
        on the fixed-point model: the same parameter block), so it would return the same
        statistics: K-means moves on to EM, EM stops."""
        if self.tol is None or self.stopped:
            return
        if self._last == "km":
            self.km_settled = True
        else:
            self.stopped = REPEATED
        self._finish()

    def _finish(self) -> None:
        if self.next_alg is None and self.stopped is None:
            self.stopped = SCHEDULE

    def summary(self) -> dict:
        return {"km_passes": self.km_done, "em_passes": self.em_done, "km_settled": self.km_settled,
                "stopped": self.stopped, "tol": self.tol}
