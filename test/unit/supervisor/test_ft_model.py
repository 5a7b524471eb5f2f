import numpy as np
from scipy.stats import multivariate_normal

from online_behavior_selection.supervisor.ft_model import GaussianFtModel


def test_matches_scipy_with_full_covariance():
    rng = np.random.default_rng(0)
    means = rng.normal(size=(3, 6))
    covs = []
    for _ in range(3):
        m = rng.normal(size=(6, 6))
        covs.append(m @ m.T + 0.5 * np.eye(6))
    model = GaussianFtModel(means, np.array(covs))
    for _ in range(10):
        z = rng.normal(size=6) * 3
        expected = [multivariate_normal(means[k], covs[k]).logpdf(z) for k in range(3)]
        assert np.allclose(model.log_likelihood(z), expected)


def test_nan_wrench_gives_no_evidence():
    model = GaussianFtModel(np.zeros((2, 6)), np.stack([np.eye(6)] * 2))
    assert np.all(np.isnan(model.log_likelihood([np.nan, 0, 0, 0, 0, 0])))
