"""Training selects as the placer does (one ordering rule)."""
import numpy as np

from gopi_geo.placer.ranking import best_per_group


def test_training_picks_as_the_placer_orders():
    from gopi_geo.scorer.train import CandidateData, selection_metrics

    score = np.array([5.0, 9.0, 1.0, 7.0, 3.0, 2.0])
    n_failed = np.array([2.0, 1.0, 3.0, 0.0, 0.0, 1.0])
    groups = np.array([0, 0, 0, 1, 1, 1])
    # case 0 has no feasible candidate: the one with the fewest failed checks (1), not the best score
    assert best_per_group(score, n_failed, groups).tolist() == [1, 3]
    dist = np.array([0.9, 0.1, 0.5, 0.2, 0.4, 0.6], np.float32)
    data = CandidateData(np.zeros((6, 1)), np.zeros((6, 1, 4)), groups, dist, score, n_failed == 0, ["a", "b"],
                         n_failed=n_failed)
    assert selection_metrics(score, data)["mean_pick_dist"] == np.float32(0.1 + 0.2) / 2
