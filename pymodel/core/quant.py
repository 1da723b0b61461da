"""Fixed-point helpers: Eq. 10 fractional-length choice and the point-cloud grid.

Eq. 9:  n = sum_i B_i 2^i 2^-fl   (bw bits, fractional length fl, which may be negative)
Eq. 10: fl = argmin_fl sum |D_float - D(bw, fl)|
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FL_SEARCH = range(-24, 49)


def round_half_up(x: np.ndarray) -> np.ndarray:
    """The PS rounding rule: floor(x + 0.5) (documented in docs/numerics.md)."""
    return np.floor(np.asarray(x, dtype=np.float64) + 0.5)


def code_range(bw: int, signed: bool) -> tuple[int, int]:
    if signed:
        return -(1 << (bw - 1)), (1 << (bw - 1)) - 1
    return 0, (1 << bw) - 1


def quantize(x: np.ndarray, bw: int, fl: int, signed: bool) -> np.ndarray:
    """Integer codes: saturate(round_half_up(x * 2^fl)) as int64."""
    lo, hi = code_range(bw, signed)
    return np.clip(round_half_up(np.asarray(x, np.float64) * 2.0**fl), lo, hi).astype(np.int64)


def dequantize(q: np.ndarray, fl: int) -> np.ndarray:
    return np.asarray(q, np.float64) * 2.0 ** (-fl)


def quant_error(x: np.ndarray, bw: int, fl: int, signed: bool) -> float:
    """Eq. 10 objective: sum |x - D(bw, fl)|."""
    return float(np.abs(x - dequantize(quantize(x, bw, fl, signed), fl)).sum())


def choose_fl(x: np.ndarray, bw: int, signed: bool, candidates=FL_SEARCH) -> int:
    """Eq. 10: the fractional length minimising the summed absolute error.

    Ties go to the smaller fl (more headroom). Raises on empty or non-finite data.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    if x.size == 0:
        raise ValueError("choose_fl: no data")
    if not np.all(np.isfinite(x)):
        raise ValueError("choose_fl: data has NaN or inf")
    best, best_err = None, np.inf
    for fl in candidates:
        err = quant_error(x, bw, fl, signed)
        if err < best_err:
            best, best_err = fl, err
    return int(best)


def covering_fl(x: np.ndarray, bw: int, candidates=FL_SEARCH) -> int:
    """The finest fractional length at which no value of ``x`` saturates a signed bw-bit code.

    This is Eq. 10 restricted to the candidates that clip nothing: below saturation the summed error
    falls as the step shrinks, so the restricted argmin is the finest covering step. Unrestricted,
    Eq. 10 trades a few clipped points for resolution; for a map that trade is ruinous (a clipped
    point lands on the grid's edge, where no component should be: docs/numerics.md section 1).
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    if x.size == 0:
        raise ValueError("covering_fl: no data")
    if not np.all(np.isfinite(x)):
        raise ValueError("covering_fl: data has NaN or inf")
    lo, hi = code_range(bw, True)
    best = None
    for fl in candidates:
        g = round_half_up(x * 2.0**fl)
        if g.min() >= lo and g.max() <= hi:
            best = fl
        else:
            break
    if best is None:
        raise ValueError(f"covering_fl: the data spans more than {bw}-bit codes at fl = {candidates[0]}")
    return int(best)


@dataclass(frozen=True)
class Grid:
    """Map between metres and the integer point grid of one frame.

    Per axis j: grid_j = (x_j - offset_j) * 2^fl_j ;  z_j = saturate(round_half_up(grid_j)) in bw
    signed bits. offset is the mid-range of the cloud per axis; fl_j the finest fractional length
    that holds every point of axis j (:func:`covering_fl`), at most ``shift_max`` finer than the
    coarsest axis (the hardware's K-means scales each axis by 4^(max(fl) - fl_j): KM_SHIFT).
    A grid unit is therefore a different length on each axis: ``lsb_m`` has three entries.
    """

    offset: tuple[float, float, float]
    fl: tuple[int, int, int]
    bw: int

    def __post_init__(self):
        if len(self.fl) != 3 or len(self.offset) != 3:
            raise ValueError("Grid: offset and fl need one entry per axis")

    @property
    def lsb_m(self) -> np.ndarray:
        """(3,) metres per grid unit, per axis."""
        return 2.0 ** (-np.asarray(self.fl, np.float64))

    @property
    def km_shift(self) -> tuple[int, int, int]:
        """KM_SHIFT per axis: max(fl) - fl_j (K-means distances in the finest axis' unit)."""
        top = max(self.fl)
        return tuple(int(top - f) for f in self.fl)

    def to_grid(self, x_m: np.ndarray) -> np.ndarray:
        return (np.asarray(x_m, np.float64) - np.asarray(self.offset)) / self.lsb_m

    def from_grid(self, g: np.ndarray) -> np.ndarray:
        return np.asarray(g, np.float64) * self.lsb_m + np.asarray(self.offset)

    def quantize_points(self, x_m: np.ndarray) -> np.ndarray:
        lo, hi = code_range(self.bw, True)
        return np.clip(round_half_up(self.to_grid(x_m)), lo, hi).astype(np.int64)

    def saturated(self, x_m: np.ndarray) -> int:
        """Number of points with at least one coordinate clipped by the grid."""
        lo, hi = code_range(self.bw, True)
        g = round_half_up(self.to_grid(x_m))
        return int(np.any((g < lo) | (g > hi), axis=1).sum())

    def as_dict(self) -> dict:
        return {"offset_m": [float(v) for v in self.offset], "fl": [int(f) for f in self.fl], "bw": self.bw,
                "lsb_m": [float(v) for v in self.lsb_m], "km_shift": list(self.km_shift)}

    @staticmethod
    def from_dict(d: dict) -> "Grid":
        return Grid(offset=tuple(float(v) for v in d["offset_m"]), fl=tuple(int(f) for f in d["fl"]), bw=int(d["bw"]))

    @staticmethod
    def fit(x_m: np.ndarray, bw: int, shift_max: int | None = None) -> "Grid":
        """The grid of a cloud; ``shift_max`` defaults to spec.json's limits.axis_shift_max (KM_SHIFT's range)."""
        if shift_max is None:
            from .spec import axis_shift_max

            shift_max = axis_shift_max()
        x = np.asarray(x_m, np.float64)
        offset = 0.5 * (x.min(axis=0) + x.max(axis=0))
        fl = [covering_fl(x[:, j] - offset[j], bw) for j in range(3)]
        coarsest = min(fl)
        fl = [min(f, coarsest + shift_max) for f in fl]
        return Grid(offset=tuple(float(v) for v in offset), fl=tuple(int(f) for f in fl), bw=bw)


def crowded_share(z: np.ndarray, k: int) -> float:
    """Share of the points whose grid cell holds more than N / K points (a component's share).

    A cell that crowded means the grid cannot split that part of the cloud between components: the
    map puts at least a whole component inside one cell, at the variance floor. A real depth frame
    voxel-filtered to the grid's scale gives 0; a cloud whose range swamps the grid (a dense
    cluster beside far-away points) gives most of its points.
    """
    z = np.asarray(z, np.int64)
    n = z.shape[0]
    _, counts = np.unique(z, axis=0, return_counts=True)
    return float(counts[counts > n / max(k, 1)].sum() / n)
