"""Force-torque measurement model: one 6-D Gaussian per task state (paper §IV-A).

z = (Fx, Fy, Fz, Tx, Ty, Tz) in the tool frame (doc/interfaces.md). Full covariances are
allowed; the Cholesky factors are computed once, so a log-density for all K states is a
triangular solve per state.
"""

from __future__ import annotations

import numpy as np

DIM = 6
_LOG_2PI = np.log(2.0 * np.pi)


class GaussianFtModel:
    def __init__(self, means, covariances):
        means = np.asarray(means, dtype=float)
        covariances = np.asarray(covariances, dtype=float)
        if means.ndim != 2 or means.shape[1] != DIM:
            raise ValueError(f"means must be (K, 6), got {means.shape}")
        k = means.shape[0]
        if covariances.shape != (k, DIM, DIM):
            raise ValueError(f"covariances must be ({k}, 6, 6), got {covariances.shape}")
        self.means = means
        self.covariances = covariances
        # raises numpy.linalg.LinAlgError if a covariance is not positive definite
        self._chol = np.linalg.cholesky(covariances)
        self._inv_chol = np.linalg.inv(self._chol)
        log_det = 2.0 * np.sum(np.log(np.diagonal(self._chol, axis1=1, axis2=2)), axis=1)
        self._norm = -0.5 * (DIM * _LOG_2PI + log_det)

    @property
    def n_states(self) -> int:
        return self.means.shape[0]

    def log_likelihood(self, wrench) -> np.ndarray:
        """log N(wrench; mu_k, Sigma_k) for every state k. NaN wrench -> all NaN (no evidence)."""
        z = np.asarray(wrench, dtype=float).reshape(DIM)
        if not np.all(np.isfinite(z)):
            return np.full(self.n_states, np.nan)
        # whitened residuals for all states at once: (K, 6)
        w = np.einsum("kij,kj->ki", self._inv_chol, z[np.newaxis, :] - self.means)
        return self._norm - 0.5 * np.einsum("ki,ki->k", w, w)


def is_symmetric_positive_definite(matrix) -> bool:
    m = np.asarray(matrix, dtype=float)
    if m.shape != (DIM, DIM) or not np.all(np.isfinite(m)) or not np.allclose(m, m.T):
        return False
    try:
        np.linalg.cholesky(m)
    except np.linalg.LinAlgError:
        return False
    return True
