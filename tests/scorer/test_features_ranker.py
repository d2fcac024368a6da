"""Scorer features on a placer CandidateSet, the shipped ranker, and training on the tiny split."""
from pathlib import Path

import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.bench.boxroom import Box, BoxRoom, box_mesh, look_at
from gopi_geo.categories import yaw_error
from gopi_geo.placer import Candidates, CandidateSet, Descriptors, Placer, descriptors
from gopi_geo.placer.checks import run_checks
from gopi_geo.placer.fit import expected_object_rect, projection_fit
from gopi_geo.scorer.features import DESCRIPTORS, FeatureConfig, candidate_features, feature_names, label_distance
from gopi_geo.scorer.model import CandidateScorer
from gopi_geo.types import Pose, SceneObservation

TINY = Path(__file__).parents[1] / "data" / "tiny"
SIZE = (0.5, 1.0, 0.8)


@pytest.fixture(scope="module")
def backed():
    """A cabinet against the +x wall of a rotated box room, masked; the scene rendered without it."""
    target = Pose([3.0 - SIZE[0] / 2, 0.6, 0.0], np.pi)
    room = BoxRoom((6.0, 5.0, 2.7), 0.6, (3.0, -1.0), 0.4, (Box(target, SIZE),))
    cam = look_at(room.world_from_room.transform([-2.0, -0.5, 1.5]), room.world_from_room.transform([2.0, 0.5, 0.3]),
                  160, 120, 80.0)
    depth, label, _ = room.render(cam)
    rows, cols = np.nonzero(label == 10)
    mask = np.zeros(depth.shape, bool)
    mask[rows.min() - 2:rows.max() + 3, cols.min() - 2:cols.max() + 3] = True
    d2, _, rgb = BoxRoom(room.size, room.yaw, room.offset, room.floor_z).render(cam)
    scene = SceneObservation(rgb, d2, mask, cam)
    prior = furniture.from_mesh(box_mesh(SIZE), "cabinet", "floor", voxel_size=0.02)
    return room, scene, prior, room.to_world(target)


def _candidate_set(scene, prior, t, yaw):
    """A CandidateSet of hand-made poses (N, 3), (N,), built like the placer builds its own."""
    pl = Placer()
    cfg = pl.config
    cs = pl.candidates(scene, prior, 0)  # the analysed scene and furniture
    mr = expected_object_rect(scene.mask_rect, cfg.candidates.mask_padding, cfg.candidates.mask_padding_px, scene.camera)
    iou = projection_fit(cs.geom, cs.furn.points, t, yaw, mr, cfg.checks.zbuffer_eps, cfg.candidates.fit_chunk)
    cands = Candidates(t, yaw, iou, len(t))
    checks = run_checks(cs.geom, cs.furn, cands, cfg.checks, [])
    desc = descriptors.compute(cs.geom, cs.furn, cands, checks, cfg.descriptors)
    return CandidateSet(cands, checks, desc, cs.geom, cs.furn, prior)


def test_features_shapes_and_frame(backed):
    room, scene, prior, ref = backed
    cs = _candidate_set(scene, prior, np.array([ref.t, ref.t]), np.array([ref.yaw, ref.yaw + np.pi]))
    X, P = candidate_features(cs, FeatureConfig(k=32))
    assert X.shape == (2, len(feature_names())) and P.shape == (2, 32, 4)
    names = feature_names()
    assert X[0, names.index("cat_cabinet")] == 1.0
    assert X[0, names.index("height_above_floor")] == pytest.approx(0.0, abs=1e-6)
    # the back wall is right behind the reference pose, and in front of the flipped one
    assert X[0, names.index("wall_back")] == pytest.approx(0.0, abs=0.02)
    assert X[1, names.index("wall_front")] == pytest.approx(0.0, abs=0.02)
    # context points are in the candidate frame: flipping the yaw mirrors x and y
    np.testing.assert_allclose(P[1, :, :2], -P[0, :, :2], atol=1e-5)
    assert set(DESCRIPTORS) == set(Descriptors.names())  # every placer descriptor is a scorer column


def pose_distance(t, yaw, ref_t, ref_yaw, symmetry=1, yaw_weight=0.3, plain_yaw_weight=0.0):
    """The training label of poses against a reference, from their errors."""
    e_t = np.linalg.norm(np.asarray(t) - ref_t, axis=1)
    return label_distance(e_t, np.degrees(yaw_error(yaw, ref_yaw, 1)), np.degrees(yaw_error(yaw, ref_yaw, symmetry)),
                          yaw_weight, plain_yaw_weight)


def test_pose_distance_symmetry():
    t = np.array([[0.3, 0.4, 0.0], [0.0, 0.0, 0.0]])
    d = pose_distance(t, np.array([0.0, np.pi]), np.zeros(3), 0.0, symmetry=1, yaw_weight=0.3)
    np.testing.assert_allclose(d, [0.5, 0.3 * np.pi])
    assert pose_distance(t, np.array([0.0, np.pi]), np.zeros(3), 0.0, symmetry=2)[1] == pytest.approx(0.0)
    assert pose_distance(t, np.array([0.0, 2.0]), np.zeros(3), 0.0, symmetry=0)[1] == 0.0


def test_plain_yaw_weight_breaks_the_symmetric_tie():
    t = np.zeros((3, 3))
    yaw = np.array([0.0, np.pi, np.pi / 2])
    d = pose_distance(t, yaw, np.zeros(3), 0.0, symmetry=0, plain_yaw_weight=0.1)
    np.testing.assert_allclose(d, [0.0, 0.1 * np.pi, 0.05 * np.pi])
    d2 = pose_distance(t, yaw, np.zeros(3), 0.0, symmetry=2, plain_yaw_weight=0.1)
    np.testing.assert_allclose(d2, [0.0, 0.1 * np.pi, 0.3 * np.pi / 2 + 0.05 * np.pi])


def test_old_ranker_json_loads_the_old_descriptor_columns(tmp_path, backed):
    import json

    from gopi_geo.scorer.features import DESCRIPTORS_V1
    from gopi_geo.scorer.ranker import LearnedRanker

    room, scene, prior, ref = backed
    cs = _candidate_set(scene, prior, np.array([ref.t]), np.array([ref.yaw]))
    old = FeatureConfig(k=16, descriptors=DESCRIPTORS_V1)
    X, P = candidate_features(cs, old)
    # the first rankers' 26 columns, whatever descriptors were added since (seat ones, mask_fit)
    assert len(DESCRIPTORS_V1) == 26 and DESCRIPTORS_V1[:2] == ("fit_iou", "overflow")
    assert DESCRIPTORS_V1[-3:] == ("n_failed", "cam_dist", "support_gap")
    assert X.shape[1] == 26 + 4 + 17  # descriptors, size and height, category one-hot
    m = CandidateScorer(hidden=8, epochs=1, seed=0).fit(np.repeat(X, 2, 0), np.repeat(P, 2, 0), np.zeros(2, int),
                                                         np.array([0.0, 1.0]))
    LearnedRanker(m, old).save(tmp_path / "r.pt")
    meta = json.loads((tmp_path / "r.pt.json").read_text())
    del meta["features"]["descriptors"]  # as written before the list was stored
    (tmp_path / "r.pt.json").write_text(json.dumps(meta))
    r = LearnedRanker.load(tmp_path / "r.pt")
    assert r.features.descriptors == DESCRIPTORS_V1
    assert r.score_candidates(cs).shape == (1,)


def test_unknown_descriptor_is_a_clear_error(backed):
    from gopi_geo.errors import GopiInputError

    room, scene, prior, ref = backed
    cs = _candidate_set(scene, prior, np.array([ref.t]), np.array([ref.yaw]))
    with pytest.raises(GopiInputError, match="features.descriptors"):
        candidate_features(cs, FeatureConfig(descriptors=("fit_iou", "no_such_thing")))


def test_shipped_ranker_prefers_the_obvious_pose(backed):
    from gopi_geo.scorer.ranker import load_default_ranker

    room, scene, prior, ref = backed
    into_room = ref.t + 1.2 * np.r_[ref.front[:2], 0.0]
    t = np.array([ref.t, ref.t + [0, 0, 0.3], ref.t, into_room])  # right, floating, facing the wall, off M
    yaw = np.array([ref.yaw, ref.yaw, ref.yaw + np.pi, ref.yaw])
    cs = _candidate_set(scene, prior, t, yaw)
    s = load_default_ranker().score_candidates(cs)
    assert np.argmax(s) == 0, s


def test_training_on_the_tiny_split_reduces_the_loss():
    from gopi_geo.scorer.train import collect

    cases = sorted((TINY / "train").iterdir())[:4]
    data = collect(cases, seed=0, features=FeatureConfig(k=16), workers=1, progress=False)
    assert len(np.unique(data.groups)) == 4 and len(data.X) == len(data.dist) == len(data.P)
    m0 = CandidateScorer(hidden=32, epochs=1, seed=0).fit(data.X, data.P, data.groups, data.dist)
    m1 = CandidateScorer(hidden=32, epochs=25, patience=25, seed=0).fit(data.X, data.P, data.groups, data.dist)
    assert m1.loss(data.X, data.P, data.groups, data.dist) < m0.loss(data.X, data.P, data.groups, data.dist)


def test_train_blend_cli_reports_a_blend_per_shipped_ranker(tmp_path):
    import json

    from click.testing import CliRunner

    from gopi_geo.cli import main
    from gopi_geo.scorer.train import BLENDS

    before = {p: p.read_text() for p in (Path(__file__).parents[2] / "scorer" / "weights").glob("*.json")}
    res = CliRunner().invoke(main, ["train", "blend", "--data", str(TINY), "--out", str(tmp_path), "--n-val", "2"])
    assert res.exit_code == 0, res.output
    rep = json.loads((tmp_path / "report.json").read_text())
    assert set(rep) == {"scorer.pt", "gb_ranker.pkl"}
    for name, r in rep.items():
        assert r["heuristic_blend"] in BLENDS and len(r["blends"]) == len(BLENDS)
        meta = json.loads((tmp_path / f"{name}.json").read_text())  # the re-blended copy is written to --out
        assert meta["heuristic_blend"] == r["heuristic_blend"] and (tmp_path / name).is_file()
    assert {p: p.read_text() for p in before} == before  # the shipped weights are never written


def test_train_blend_cli_without_val_cases_is_a_clear_error(tmp_path):
    from click.testing import CliRunner

    from gopi_geo.cli import main

    import json

    empty = tmp_path / "data"  # a benchmark whose manifest lists no val cases
    empty.mkdir()
    (empty / "manifest.json").write_text(json.dumps({"splits": {"train": [], "val": [], "test": []}}))
    res = CliRunner().invoke(main, ["train", "blend", "--data", str(empty), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "no cases in its val split" in res.output


def test_train_select_cli_pools_the_val_splits_and_names_the_best(tmp_path):
    import json

    from click.testing import CliRunner

    from gopi_geo.cli import main
    from gopi_geo.scorer.ranker import DEFAULT_MODEL, GB_MODEL

    res = CliRunner().invoke(main, ["train", "select", str(DEFAULT_MODEL), str(GB_MODEL), "--data", str(TINY),
                                    "--data", str(TINY), "--n-val", "2", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    rep = json.loads((tmp_path / "report.json").read_text())
    assert len(list(tmp_path.glob("candidates_val_*.npz"))) == 2
    for r in rep["rankers"].values():
        a, b = r["splits"].values()  # the same split twice: same picks, pooled = either
        assert a == b and a["n_cases"] == 2
        assert abs(r["mean_pick_dist"] - a["mean_pick_dist"]) < 1e-9
    assert rep["best"] == min(rep["rankers"], key=lambda k: rep["rankers"][k]["mean_pick_dist"])
    assert f"best: {rep['best']}" in res.output


def test_fit_models_writes_both_rankers_with_their_blend(tmp_path):
    import json

    from gopi_geo.scorer.ranker import LearnedRanker
    from gopi_geo.scorer.train import BLENDS, collect, fit_models

    fc = FeatureConfig(k=16)
    train = collect(sorted((TINY / "train").iterdir())[:3], seed=0, features=fc, workers=1, progress=False)
    val = collect(sorted((TINY / "val").iterdir())[:2], seed=0, features=fc, workers=1, progress=False)
    np.testing.assert_allclose(train.relabelled().dist, train.dist, atol=1e-5)  # the labels collect wrote
    tied = train.relabelled(plain_yaw_weight=0.1)
    np.testing.assert_allclose(tied.dist - train.dist, 0.1 * np.radians(train.e_yaw), atol=1e-5)
    rep = fit_models(train, val, tmp_path, epochs=2, seed=0, features=fc, progress=False, hidden=24)
    assert rep["best"] in ("nn", "gb") and rep["hidden"] == 24
    for name, file in (("nn", "scorer.pt"), ("gb", "gb_ranker.pkl")):
        assert rep[name]["heuristic_blend"] in BLENDS
        r = LearnedRanker.load(tmp_path / file)
        assert r.heuristic_blend == rep[name]["heuristic_blend"] and r.features == fc
    assert LearnedRanker.load(tmp_path / "scorer.pt").model.hidden == 24
    assert (tmp_path / "training_curve.png").is_file()
    assert json.loads((tmp_path / "report.json").read_text())["n_val_cases"] == 2


def test_wide_context_reaches_the_room_and_keeps_the_local_rows(backed):
    from gopi_geo.scorer.features import context_view
    from gopi_geo.errors import GopiInputError

    room, scene, prior, ref = backed
    cs = _candidate_set(scene, prior, np.array([ref.t, ref.t]), np.array([ref.yaw, ref.yaw + np.pi]))
    local, wide = FeatureConfig(k=32), FeatureConfig(k=32, wide_k=48)
    _, P0 = candidate_features(cs, local)
    _, P = candidate_features(cs, wide)
    assert P.shape == (2, 80, 5) and wide.n_points == 80 and wide.channels == 5
    np.testing.assert_array_equal(P[:, :32, :4], P0)  # the local rows are the plain context
    assert (P[:, :32, 4] == 0).all() and (P[:, 32:, 4] == P[:, 32:, 3]).all() and P[:, 32:, 3].all()
    fwd = P[0, 32:, 0] * wide.wide_radius  # metres ahead of the reference pose
    # the back wall is 0.25 m behind the cabinet's centre: nothing lies further back than it plus a
    # wide voxel; the room ahead is seen beyond the local radius
    assert fwd.min() >= -(SIZE[0] / 2 + wide.wide_voxel) and fwd.max() > local.radius
    assert (np.hypot(P[0, 32:, 0], P[0, 32:, 1]) <= 1.0 + 1e-6).all()
    np.testing.assert_allclose(P[1, 32:, :2], -P[0, 32:, :2], atol=1e-5)
    np.testing.assert_array_equal(context_view(P, wide, local), P0)
    _, Pd = candidate_features(cs, FeatureConfig(k=32, wide_k=48, drop=("wide_context",)))
    np.testing.assert_array_equal(Pd[:, :32], P[:, :32])
    assert not Pd[:, 32:].any()
    with pytest.raises(GopiInputError, match="features"):
        context_view(P0, local, wide)


def test_ranker_with_wide_context_round_trips(tmp_path, backed):
    from gopi_geo.scorer.ranker import LearnedRanker

    room, scene, prior, ref = backed
    cs = _candidate_set(scene, prior, np.array([ref.t, ref.t]), np.array([ref.yaw, ref.yaw + np.pi]))
    fc = FeatureConfig(k=16, wide_k=8, wide_radius=3.0, wide_pool=64)
    X, P = candidate_features(cs, fc)
    m = CandidateScorer(hidden=8, epochs=2, seed=0).fit(X, P, np.zeros(2, int), np.array([0.0, 1.0]))
    LearnedRanker(m, fc).save(tmp_path / "w.pt")
    r = LearnedRanker.load(tmp_path / "w.pt")
    assert r.features == fc
    np.testing.assert_array_equal(r.score_candidates(cs), m.score(X, P))


def test_train_select_cli_serves_a_local_and_a_wide_ranker_from_one_collection(tmp_path):
    import json

    from click.testing import CliRunner

    from gopi_geo.cli import main
    from gopi_geo.scorer.features import context_view
    from gopi_geo.scorer.ranker import LearnedRanker
    from gopi_geo.scorer.train import CandidateData, collect

    local, wide = FeatureConfig(k=16), FeatureConfig(k=16, wide_k=8, wide_pool=64)
    data = collect(sorted((TINY / "train").iterdir())[:2], seed=0, features=wide, workers=1, progress=False)
    for name, fc in (("local.pt", local), ("wide.pt", wide)):
        P = context_view(data.P, wide, fc)
        LearnedRanker(CandidateScorer(hidden=8, epochs=1, seed=0).fit(data.X, P, data.groups, data.dist), fc).save(
            tmp_path / name)
    res = CliRunner().invoke(main, ["train", "select", str(tmp_path / "local.pt"), str(tmp_path / "wide.pt"), "--data",
                                    str(TINY), "--n-val", "2", "--out", str(tmp_path / "sel")])
    assert res.exit_code == 0, res.output
    rep = json.loads((tmp_path / "sel" / "report.json").read_text())
    assert len(rep["rankers"]) == 2
    (cache,) = (tmp_path / "sel").glob("candidates_val_*.npz")
    assert CandidateData.load(cache).P.shape[1:] == (wide.n_points, 5)
    other = FeatureConfig(k=16, wide_k=4, wide_pool=64)  # two different wide contexts cannot share one collection
    LearnedRanker(CandidateScorer(hidden=8, epochs=1, seed=0).fit(
        data.X, np.zeros((len(data.X), 20, 5), np.float32), data.groups, data.dist), other).save(tmp_path / "other.pt")
    res = CliRunner().invoke(main, ["train", "select", str(tmp_path / "wide.pt"), str(tmp_path / "other.pt"), "--data",
                                    str(TINY), "--n-val", "2", "--out", str(tmp_path / "sel2")])
    assert res.exit_code == 2 and "differ in their context" in res.output


def _tiny_ranker(cs, fc, dist, seed=0):
    """A LearnedRanker of a small CandidateScorer fitted on one CandidateSet's candidates."""
    from gopi_geo.scorer.ranker import LearnedRanker

    X, P = candidate_features(cs, fc)
    m = CandidateScorer(hidden=8, epochs=2, seed=seed).fit(X, P, np.zeros(len(X), int), np.asarray(dist, float))
    return LearnedRanker(m, fc)


def test_ranker_ensemble_averages_standardised_members_and_round_trips(tmp_path, backed):
    from gopi_geo.errors import GopiInputError
    from gopi_geo.scorer.features import DESCRIPTORS_V1
    from gopi_geo.scorer.ranker import LearnedRanker, RankerEnsemble, load_ranker, standardise

    room, scene, prior, ref = backed
    t = np.array([ref.t, ref.t, ref.t + [0.0, 0.0, 0.3], ref.t + 1.2 * np.r_[ref.front[:2], 0.0]])
    cs = _candidate_set(scene, prior, t, np.array([ref.yaw, ref.yaw + np.pi, ref.yaw, ref.yaw]))
    # one member without the seat descriptors or the wide context, one with both: each reads its own view
    local = FeatureConfig(k=16, descriptors=DESCRIPTORS_V1)
    wide = FeatureConfig(k=16, wide_k=8, wide_radius=3.0, wide_pool=64)
    a, b = _tiny_ranker(cs, local, [0, 1, 2, 3]), _tiny_ranker(cs, wide, [0, 2, 1, 3], seed=1)
    ens = RankerEnsemble([a, b])
    assert ens.features == wide  # all descriptors, the wide context
    expected = (standardise(a.score_candidates(cs)) + standardise(b.score_candidates(cs))) / 2
    np.testing.assert_allclose(ens.score_candidates(cs), expected, atol=1e-12)
    h = np.array([3.0, 0.0, 1.0, 2.0])
    ens.heuristic_blend = 0.5
    np.testing.assert_allclose(ens.score_candidates(cs, heuristic=h), standardise(expected) + 0.5 * standardise(h),
                               atol=1e-12)
    ens.save(tmp_path / "e.pt")
    back = load_ranker(tmp_path / "e.pt")
    assert isinstance(back, RankerEnsemble) and back.heuristic_blend == 0.5
    assert [m.features for m in back.members] == [local, wide]
    np.testing.assert_array_equal(back.score_candidates(cs, heuristic=h), ens.score_candidates(cs, heuristic=h))
    with pytest.raises(GopiInputError, match="load_ranker"):
        LearnedRanker.load(tmp_path / "e.pt")
    # member weights: a weighted mean of the standardised scores, kept through save / load
    w3 = RankerEnsemble([a, b], weights=[3.0, 1.0])
    np.testing.assert_allclose(w3.weights, [0.75, 0.25])
    np.testing.assert_allclose(w3.score_candidates(cs), 0.75 * standardise(a.score_candidates(cs))
                               + 0.25 * standardise(b.score_candidates(cs)), atol=1e-12)
    w3.save(tmp_path / "w3.pt")
    np.testing.assert_allclose(load_ranker(tmp_path / "w3.pt").weights, [0.75, 0.25])
    with pytest.raises(GopiInputError, match="weights"):
        RankerEnsemble([a, b], weights=[1.0, -1.0])


def test_ranker_ensemble_rejects_members_that_cannot_share_features(backed):
    from gopi_geo.errors import GopiInputError
    from gopi_geo.scorer.ranker import RankerEnsemble

    room, scene, prior, ref = backed
    cs = _candidate_set(scene, prior, np.array([ref.t, ref.t]), np.array([ref.yaw, ref.yaw + np.pi]))
    a, b = _tiny_ranker(cs, FeatureConfig(k=16), [0, 1]), _tiny_ranker(cs, FeatureConfig(k=32), [0, 1])
    with pytest.raises(GopiInputError, match="members"):
        RankerEnsemble([])
    with pytest.raises(GopiInputError, match="members"):
        RankerEnsemble([a.model])  # a bare model, not a LearnedRanker
    with pytest.raises(GopiInputError, match="^features: .*differ in their context"):
        RankerEnsemble([a, b])


def test_train_ensemble_cli_chooses_a_blend_and_select_reads_the_ensemble(tmp_path):
    import json

    from click.testing import CliRunner

    from gopi_geo.cli import main
    from gopi_geo.scorer.features import context_view
    from gopi_geo.scorer.ranker import LearnedRanker, RankerEnsemble, load_ranker
    from gopi_geo.scorer.train import BLENDS, collect

    local, wide = FeatureConfig(k=16), FeatureConfig(k=16, wide_k=8, wide_pool=64)
    data = collect(sorted((TINY / "train").iterdir())[:2], seed=0, features=wide, workers=1, progress=False)
    for name, fc in (("local.pt", local), ("wide.pt", wide)):
        LearnedRanker(CandidateScorer(hidden=8, epochs=1, seed=0).fit(
            data.X, context_view(data.P, wide, fc), data.groups, data.dist), fc).save(tmp_path / name)
    out = tmp_path / "ens" / "scorer.pt"
    res = CliRunner().invoke(main, ["train", "ensemble", str(tmp_path / "local.pt"), str(tmp_path / "wide.pt"), "--data",
                                    str(TINY), "--n-val", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    ens = load_ranker(out)
    assert isinstance(ens, RankerEnsemble) and len(ens.members) == 2 and ens.heuristic_blend in BLENDS
    rep = json.loads((tmp_path / "ens" / "scorer_report.json").read_text())
    assert rep["heuristic_blend"] == ens.heuristic_blend and set(map(float, rep["blends"])) == set(BLENDS)
    assert (tmp_path / "ens" / "candidates_val.npz").is_file()
    res = CliRunner().invoke(main, ["train", "select", str(out), str(tmp_path / "local.pt"), "--data", str(TINY),
                                    "--n-val", "2", "--out", str(tmp_path / "sel")])
    assert res.exit_code == 0, res.output
    assert str(out) in json.loads((tmp_path / "sel" / "report.json").read_text())["rankers"]
    # an ensemble file is one member: its two members share its half of the weight
    res = CliRunner().invoke(main, ["train", "ensemble", str(out), str(tmp_path / "wide.pt"), "--data", str(TINY),
                                    "--n-val", "2", "--out", str(tmp_path / "ens2" / "scorer.pt")])
    assert res.exit_code == 0, res.output
    ens2 = load_ranker(tmp_path / "ens2" / "scorer.pt")
    assert len(ens2.members) == 3
    np.testing.assert_allclose(ens2.weights, [0.25, 0.25, 0.5])


def test_fit_models_separate_wide_gives_the_wide_rows_their_own_encoder(tmp_path):
    from gopi_geo.scorer.ranker import LearnedRanker
    from gopi_geo.scorer.train import collect, fit_models

    fc = FeatureConfig(k=16, wide_k=8, wide_pool=64)
    data = collect(sorted((TINY / "train").iterdir())[:2], seed=0, features=fc, workers=1, progress=False)
    rep = fit_models(data, data, tmp_path, epochs=1, seed=0, features=fc, progress=False, hidden=8, separate_wide=True)
    assert rep["wide_from"] == 16
    r = LearnedRanker.load(tmp_path / "scorer.pt")
    assert r.model.wide_from == 16 and hasattr(r.model.net_, "wide_point")
    assert fit_models(data, data, tmp_path / "shared", epochs=1, seed=0, features=fc, progress=False,
                      hidden=8)["wide_from"] == 0
