"""UpdateParam: statistics of one pass -> parameters of the next (paper Alg. 1/2, lines 15-20).

This runs on the PS (the ARM, in float64). One function serves the float reference,
the fixed-point model and the co-simulation PS, so that they cannot drift apart.

Rules (docs/numerics.md, "UpdateParam"):
- mass n_k = eta_k / unit (unit = responsibility code of one whole point);
- a component with n_k < EMPTY_MASS (less than one point of responsibility) is *empty*:
  it keeps its previous mean and variance and gets weight 0;
- pi_k = n_k / sum_j n_j over non-empty components (dropped points do not count);
- mu_k = rho_k / eta_k;  var_k = tau_k / eta_k - mu_k^2 (= (tau eta - rho^2) / eta^2);
- var_k = max(var_k, 0) + reg (reg is the variance regularisation, scikit-learn's reg_covar);
- var_k = max(var_k, floor): the variance floor, per axis. The fixed-point PS sets it to the
  smallest variance the parameter block can express (RStd's largest code, docs/numerics.md
  section 8), so the map never claims a precision the hardware did not evaluate; the float
  reference has none unless asked (``game fit --var-floor``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EMPTY_MASS = 1.0


@dataclass
class Params:
    """A diagonal GMM: pi (K,), mu (K,3), var (K,3), in whatever length unit the caller uses."""

    pi: np.ndarray
    mu: np.ndarray
    var: np.ndarray

    @property
    def k(self) -> int:
        return int(self.pi.shape[0])

    def copy(self) -> "Params":
        return Params(self.pi.copy(), self.mu.copy(), self.var.copy())


def update_params(
    eta: np.ndarray,
    rho: np.ndarray,
    tau: np.ndarray,
    prev: Params,
    *,
    unit: float = 1.0,
    reg: float | np.ndarray = 0.0,
    floor: float | np.ndarray = 0.0,
) -> tuple[Params, np.ndarray]:
    """Return the next parameters and the boolean mask of empty components.

    ``reg`` and ``floor`` are scalars or (3,) per-axis values in the caller's unit squared."""
    eta = np.asarray(eta, np.float64)
    rho = np.asarray(rho, np.float64)
    tau = np.asarray(tau, np.float64)
    mass = eta / unit
    empty = mass < EMPTY_MASS
    live = ~empty
    mu = prev.mu.astype(np.float64).copy()
    var = prev.var.astype(np.float64).copy()
    if np.any(live):
        e = eta[live][:, None]
        mu[live] = rho[live] / e
        var[live] = np.maximum(np.maximum(tau[live] / e - mu[live] ** 2, 0.0) + reg, floor)
    pi = np.zeros_like(mass)
    tot = mass[live].sum()
    if tot > 0:
        pi[live] = mass[live] / tot
    return Params(pi=pi, mu=mu, var=var), empty
