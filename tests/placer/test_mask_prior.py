"""The mask prior: M's margins around the visible rectangle, scored under careful and quick drawing."""
import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.bench.boxroom import box_mesh
from gopi_geo.bench.mask_padding import SIZE, padded_case
from gopi_geo.config import CandidateConfig, MaskPrior, PlacerConfig
from gopi_geo.errors import GopiInputError
from gopi_geo.placer import Placer
from gopi_geo.placer.fit import mask_log_likelihood


SIZE_PX = (320, 240)  # image size of the analytic case


def test_likelihood_of_known_margins():
    p = MaskPrior(tight_mean=0.05, tight_sd=0.02, tight_px=0.0, rough_centre_sd=0.1, rough_sum_mean=0.3,
                  rough_sum_sd=0.1, rough_sum_range=(0.0, 1.0), rough_any=0.2, rough_edge=0.05, sd_px=0.0)
    M = (100, 100, 199, 199)
    R = np.array([[105, 105, 194, 194]])  # 5 px gaps on a 90 px rectangle: pad 0.0556 per side
    z = (5 / 90 - 0.05) / 0.02
    want_tight = 4 * (-0.5 * z ** 2 - np.log(0.02 * 90))  # a density over gaps in pixels
    assert mask_log_likelihood(R, M, (640, 480), p, "tight")[0] == pytest.approx(want_tight)
    # rough, per axis: the gaps' difference (0 px) ~ N(0, 0.1 * 90); their sum (10 px) ~ 0.8 N(0.3 * 90,
    # 0.1 * 90) + 0.2 flat on [0, 90] px with shoulders of 0.05 * 90 px (10 px lies inside it)
    centre = -np.log(np.sqrt(2 * np.pi) * 9.0)
    typical = -0.5 * ((10 - 27) / 9.0) ** 2 - np.log(np.sqrt(2 * np.pi) * 9.0)
    anything = -np.log(90 + np.sqrt(2 * np.pi) * 4.5)
    want_rough = 2 * (centre + np.logaddexp(np.log(0.8) + typical, np.log(0.2) + anything))
    assert mask_log_likelihood(R, M, (640, 480), p, "rough")[0] == pytest.approx(want_rough)
    auto = mask_log_likelihood(R, M, (640, 480), p, "auto")[0]
    assert auto == pytest.approx(np.logaddexp(np.log(0.5) + want_tight, np.log(0.5) + want_rough))
    # an off-centre M (10 px more on the left than on the right) costs the centre term only
    Rs = np.array([[110, 105, 199, 194]])  # left gap 10, right gap 0: the same sum, difference 10 px
    shifted = mask_log_likelihood(Rs, M, (640, 480), p, "rough")[0]
    assert shifted == pytest.approx(want_rough - 0.5 * (10 / 9.0) ** 2)
    # a very loose M (40 px a side on 90 px: sum 80 px, far beyond the typical 27 +- 9) stays in the flat part
    Rl = np.array([[140, 140, 229, 229]])
    Ml = (100, 100, 269, 269)
    typ_l = -0.5 * ((80 - 27) / 9.0) ** 2 - np.log(np.sqrt(2 * np.pi) * 9.0)
    want_l = 2 * (centre + np.logaddexp(np.log(0.8) + typ_l, np.log(0.2) + anything))
    assert mask_log_likelihood(Rl, Ml, (640, 480), p, "rough")[0] == pytest.approx(want_l)
    assert want_l > want_rough - 2 * 1.7  # barely less likely than a typical quick mask
    # a density over pixels: the same margins around a rectangle twice as large are not more likely
    R2, M2 = np.array([[110, 110, 289, 289]]), (100, 100, 299, 299)  # 10 px gaps on 180 px: the same pad
    assert mask_log_likelihood(R2, M2, (640, 480), p, "tight")[0] == pytest.approx(want_tight - 4 * np.log(2))
    # a side on the image border tells nothing: only three sides count; the rough axis with one side
    # left has that gap alone (half the sum's densities)
    Mb = (0, 100, 199, 199)
    z0 = (5 / 90 - 0.05) / 0.02
    assert mask_log_likelihood(R, Mb, (640, 480), p, "tight")[0] == pytest.approx(3 * (-0.5 * z0 ** 2 - np.log(1.8)))
    typ_1 = -0.5 * ((5 - 13.5) / 4.5) ** 2 - np.log(np.sqrt(2 * np.pi) * 4.5)
    any_1 = -np.log(45 + np.sqrt(2 * np.pi) * 4.5)
    want_b = want_rough / 2 + np.logaddexp(np.log(0.8) + typ_1, np.log(0.2) + any_1)
    assert mask_log_likelihood(R, Mb, (640, 480), p, "rough")[0] == pytest.approx(want_b)
    assert mask_log_likelihood(np.array([[-1, -1, -2, -2]]), M, (640, 480), p, "auto")[0] == -np.inf


def _case(pads):
    """The analytic cabinet of ``bench/mask_padding.py``, M its visible box padded by ``pads``."""
    return padded_case(pads, SIZE_PX)


def test_unknown_mask_mode_is_an_input_error():
    scene, _ = _case((0.05, 0.05, 0.05, 0.05))
    prior = furniture.from_mesh(box_mesh(SIZE), "cabinet", "floor", voxel_size=0.02)
    with pytest.raises(GopiInputError, match="mask"):
        Placer(PlacerConfig(candidates=CandidateConfig(mask="loose"))).place(scene, prior)


@pytest.fixture(scope="module")
def cabinet_prior():
    return furniture.from_mesh(box_mesh(SIZE), "cabinet", "floor", voxel_size=0.02)


def _placed(pads, prior, mask="auto"):
    scene, truth = _case(pads)
    pose = Placer(PlacerConfig(candidates=CandidateConfig(mask=mask))).place(scene, prior, seed=0).pose
    return np.asarray(pose.t), np.asarray(truth.t)


def test_placement_does_not_depend_on_how_loosely_m_was_drawn(cabinet_prior):
    """The issue's test: masks padded 0 %, 20 %, 40 % and offset sideways (30 % left, 10 % right) put
    the free-standing cabinet within 0.3 m of the tight-mask placement (which is within 5 cm of the
    truth). The first wave's rule (``mask="iou"``) fails it: a 40 % M puts the cabinet 0.6 m nearer."""
    tight, truth = _placed((0.05,) * 4, cabinet_prior)
    assert np.linalg.norm(tight[:2] - truth[:2]) < 0.05
    for pads in ((0.0,) * 4, (0.2,) * 4, (0.4,) * 4, (0.3, 0.2, 0.1, 0.2)):
        t, _ = _placed(pads, cabinet_prior)
        assert np.linalg.norm(t[:2] - tight[:2]) < 0.3, pads
    t, _ = _placed((0.4,) * 4, cabinet_prior, mask="iou")
    assert np.linalg.norm(t[:2] - tight[:2]) > 0.5
