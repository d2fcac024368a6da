"""The one ordering rule of the placer and of the scorer's training."""
import numpy as np

from gopi_geo.placer.ranking import order_candidates


def test_order_feasible_first_then_fewest_failed_checks():
    score = np.array([5.0, 9.0, 1.0, 7.0, 3.0, 2.0])
    n_failed = np.array([1.0, 2.0, 0.0, 1.0, 0.0, 0.0])
    # feasible (0 failed) by score: 4 (3.0), 5 (2.0), 2 (1.0); then 1 failed: 3 (7.0), 0 (5.0); then 1 (9.0)
    assert order_candidates(score, n_failed).tolist() == [4, 5, 2, 3, 0, 1]
    # ties keep the input order
    assert order_candidates(np.ones(3), np.zeros(3)).tolist() == [0, 1, 2]
