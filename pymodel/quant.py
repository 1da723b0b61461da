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


@dataclass(frozen=True)
class Grid:
    """Map between metres and the integer point grid of one frame.

    grid = (x - offset) * 2^fl ;  z = saturate(round_half_up(grid)) in bw signed bits.
    offset is the mid-range of the cloud per axis; fl comes from Eq. 10 over all coordinates.
    """

    offset: tuple[float, float, float]
    fl: int
    bw: int

    @property
    def lsb_m(self) -> float:
        return 2.0 ** (-self.fl)

    def to_grid(self, x_m: np.ndarray) -> np.ndarray:
        return (np.asarray(x_m, np.float64) - np.asarray(self.offset)) * 2.0**self.fl

    def from_grid(self, g: np.ndarray) -> np.ndarray:
        return np.asarray(g, np.float64) * 2.0 ** (-self.fl) + np.asarray(self.offset)

    def quantize_points(self, x_m: np.ndarray) -> np.ndarray:
        lo, hi = code_range(self.bw, True)
        return np.clip(round_half_up(self.to_grid(x_m)), lo, hi).astype(np.int64)

    def saturated(self, x_m: np.ndarray) -> int:
        """Number of points with at least one coordinate clipped by the grid."""
        lo, hi = code_range(self.bw, True)
        g = round_half_up(self.to_grid(x_m))
        return int(np.any((g < lo) | (g > hi), axis=1).sum())

    @staticmethod
    def fit(x_m: np.ndarray, bw: int) -> "Grid":
        x = np.asarray(x_m, np.float64)
        offset = 0.5 * (x.min(axis=0) + x.max(axis=0))
        fl = choose_fl(x - offset, bw, signed=True)
        return Grid(offset=tuple(float(v) for v in offset), fl=fl, bw=bw)
