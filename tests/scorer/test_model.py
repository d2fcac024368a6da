import numpy as np
import pytest

from gopi_geo.errors import GopiInputError
from gopi_geo.scorer.model import CandidateScorer, GBRanker, mean_top1_distance, target_distribution, top1_hit_rate


def _toy(n_cases=60, n_cand=12, seed=0):
    """Candidates whose distance to the reference is a noisy function of descriptor 0 and of the mean
    height of their local points: a learnable ranking."""
    rng = np.random.default_rng(seed)
    N = n_cases * n_cand
    X = rng.normal(size=(N, 5)).astype(np.float32)
    P = rng.normal(size=(N, 16, 3)).astype(np.float32)
    P[:, :, 2] += rng.normal(size=(N, 1))
    dist = np.abs(X[:, 0]) + 0.5 * np.abs(P[:, :, 2].mean(1)) + 0.05 * rng.random(N)
    groups = np.repeat(np.arange(n_cases), n_cand)
    return X, P, groups, dist.astype(np.float32)


def test_target_distribution_sums_to_one_per_case():
    t = target_distribution(np.array([0.0, 1.0, 0.5, 0.2]), np.array([0, 0, 1, 1]), 0.5)
    np.testing.assert_allclose([t[:2].sum(), t[2:].sum()], [1.0, 1.0])
    assert t[0] > t[1] and t[3] > t[2]


def test_scorer_training_reduces_loss_and_ranks():
    X, P, g, d = _toy()
    m = CandidateScorer(hidden=32, epochs=1, seed=0).fit(X, P, g, d)
    first = m.loss(X, P, g, d)
    m = CandidateScorer(hidden=32, epochs=30, patience=30, seed=0).fit(X, P, g, d)
    assert m.loss(X, P, g, d) < first
    assert m.history_.train_loss[-1] < m.history_.train_loss[0]
    s = m.score(X, P)
    rand = np.random.default_rng(1).random(len(d))
    assert mean_top1_distance(s, d, g) < 0.6 * mean_top1_distance(rand, d, g)
    assert top1_hit_rate(s, d, g) > 0.3


def test_scorer_save_load_identical(tmp_path):
    X, P, g, d = _toy(20, 6)
    m = CandidateScorer(hidden=16, epochs=3, seed=3, feature_names=("a", "b", "c", "d", "e")).fit(X, P, g, d)
    m.save(tmp_path / "s.pt")
    m2 = CandidateScorer.load(tmp_path / "s.pt")
    np.testing.assert_array_equal(m.score(X, P), m2.score(X, P))
    assert m2.feature_names == ("a", "b", "c", "d", "e")


def test_scorer_is_deterministic():
    X, P, g, d = _toy(20, 6)
    a = CandidateScorer(hidden=16, epochs=3, seed=5).fit(X, P, g, d).score(X, P)
    b = CandidateScorer(hidden=16, epochs=3, seed=5).fit(X, P, g, d).score(X, P)
    np.testing.assert_array_equal(a, b)


def test_gb_ranker_fit_score_save_load(tmp_path):
    X, P, g, d = _toy()
    m = GBRanker(max_iter=100).fit(X, None, g, d)
    s = m.score(X)
    rand = np.random.default_rng(1).random(len(d))
    assert mean_top1_distance(s, d, g) < mean_top1_distance(rand, d, g)
    m.save(tmp_path / "gb.pkl")  # after scoring: the process-local thread controller is not pickled
    np.testing.assert_array_equal(GBRanker.load(tmp_path / "gb.pkl").score(X), s)
    from gopi_geo.errors import GopiInputError

    with pytest.raises(GopiInputError, match="feature columns"):
        m.score(X[:, :-1])


def test_unfitted_and_bad_shapes_raise():
    from gopi_geo.errors import GopiInputError
    with pytest.raises(GopiInputError, match="not fitted"):
        CandidateScorer().score(np.zeros((2, 3)))
    with pytest.raises(GopiInputError, match="X: expected shape"):
        CandidateScorer().fit(np.zeros(3), None, np.zeros(3), np.zeros(3))


def test_group_standardise_per_case():
    from gopi_geo.scorer.train import group_standardise

    s = np.array([1.0, 3.0, 10.0, 10.0, 10.0, -2.0, 0.0, 2.0])
    g = np.array([0, 0, 1, 1, 1, 2, 2, 2])
    z = group_standardise(s, g)
    np.testing.assert_allclose(z[:2], [-1.0, 1.0])
    np.testing.assert_array_equal(z[2:5], 0.0)  # a constant case carries no preference
    np.testing.assert_allclose(z[5:], [-np.sqrt(1.5), 0.0, np.sqrt(1.5)])


def _blend_data(n_cases=40, n_cand=8, seed=0):
    from gopi_geo.scorer.train import CandidateData

    rng = np.random.default_rng(seed)
    N = n_cases * n_cand
    dist = rng.random(N).astype(np.float32)
    groups = np.repeat(np.arange(n_cases), n_cand)
    return CandidateData(np.zeros((N, 1), np.float32), np.zeros((N, 1, 3), np.float32), groups, dist,
                         heur=-dist.astype(np.float32), feasible=np.ones(N, bool), cases=list(range(n_cases)),
                         e_t=dist, e_yaw=np.zeros(N, np.float32), e_yaw_sym=np.zeros(N, np.float32))


def test_choose_blend_follows_the_better_signal():
    from gopi_geo.scorer.train import BLENDS, choose_blend

    data = _blend_data()  # the heuristic is perfect (-distance)
    noise = np.random.default_rng(1).normal(size=len(data.dist))
    blend, table = choose_blend(noise, data)
    assert blend == max(BLENDS) and set(table) == set(BLENDS)
    assert table[blend]["top1_hit"] > table[0.0]["top1_hit"]
    data.heur = data.dist.copy()  # now the heuristic is exactly wrong and the model exact
    blend, _ = choose_blend(-data.dist, data)
    assert blend == 0.0


def test_ranker_blend_zero_keeps_the_model_ranking():
    from gopi_geo.scorer.ranker import standardise

    s = np.array([0.3, -1.0, 2.0, 0.5])
    z = standardise(s)
    assert z.mean() == pytest.approx(0.0) and z.std() == pytest.approx(1.0)
    np.testing.assert_array_equal(np.argsort(z), np.argsort(s))
    np.testing.assert_array_equal(standardise(np.full(3, 4.0)), 0.0)


def test_model_state_round_trips_and_names_a_wrong_kind():
    X, P, groups, dist = _toy(10, 6)
    nn = CandidateScorer(hidden=8, epochs=2, seed=0).fit(X, P, groups, dist)
    gb = GBRanker(max_iter=20, seed=0).fit(X, None, groups, dist)
    np.testing.assert_array_equal(CandidateScorer.from_state(nn.state()).score(X, P), nn.score(X, P))
    np.testing.assert_array_equal(GBRanker.from_state(gb.state()).score(X), gb.score(X))
    with pytest.raises(GopiInputError, match="^blob: not a CandidateScorer"):
        CandidateScorer.from_state(gb.state(), "blob")
    with pytest.raises(GopiInputError, match="^blob: not a GBRanker"):
        GBRanker.from_state(nn.state(), "blob")


def test_separate_wide_encoder_reads_the_wide_rows_and_round_trips(tmp_path):
    X, P, groups, dist = _toy(10, 6)
    P = np.concatenate([P, np.ones_like(P[..., :1])], axis=2)  # 16 rows, 4 channels
    m = CandidateScorer(hidden=8, epochs=2, seed=0, wide_from=10).fit(X, P, groups, dist)
    assert hasattr(m.net_, "wide_point")
    wide_moved = P.copy()
    wide_moved[:, 10:, :3] += 5.0
    assert not np.allclose(m.score(X, wide_moved), m.score(X, P))
    m.save(tmp_path / "w.pt")
    back = CandidateScorer.load(tmp_path / "w.pt")
    assert back.wide_from == 10
    np.testing.assert_array_equal(back.score(X, P), m.score(X, P))
    with pytest.raises(GopiInputError, match="^P: wide_from=16"):
        CandidateScorer(hidden=8, epochs=1, wide_from=16).fit(X, P, groups, dist)


@pytest.mark.parametrize("wide_from", [0, 3])
def test_the_point_encoder_pools_as_max_over_the_points_of_the_per_point_mlp(wide_from):
    import torch

    from gopi_geo.scorer.model import _build_net

    net = _build_net(4, 5, 16, True, wide_from)
    g = torch.Generator().manual_seed(1)
    x, p = torch.randn(7, 4, generator=g), torch.randn(7, 9, 5, generator=g)
    with torch.no_grad():
        if wide_from:
            pooled = [net.point(p[:, :wide_from]).max(dim=1).values, net.wide_point(p[:, wide_from:]).max(dim=1).values]
        else:
            pooled = [net.point(p).max(dim=1).values]
        want = net.head(torch.cat([net.desc(x), *pooled], dim=1)).squeeze(1)
        torch.testing.assert_close(net(x, p), want, rtol=1e-6, atol=1e-6)
