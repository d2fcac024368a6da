"""The default segmenter of generated pictures: colour difference to the background, shadows excluded."""
from __future__ import annotations

import numpy as np

from gopi_geo.generate.segment import SegmentConfig, difference_segmenter


def test_furniture_is_segmented_and_a_shadow_is_not():
    bg = np.full((60, 80, 3), [120, 110, 100], np.uint8)
    img = bg.copy()
    img[10:30, 20:40] = [200, 40, 40]  # the furniture
    img[35:45, 20:60] = (bg[35:45, 20:60] * 0.6).astype(np.uint8)  # its shadow: darker, same chromaticity
    img[50:52, 70:72] = [0, 255, 0]  # 4 px of noise: under min_area
    region = np.zeros((60, 80), bool)
    region[5:55, 10:75] = True
    m = difference_segmenter(img, bg, region)
    want = np.zeros((60, 80), bool)
    want[10:30, 20:40] = True
    assert np.array_equal(m, want)
    # without the shadow test the shadow counts as furniture; outside the region nothing is segmented
    m2 = difference_segmenter(img, bg, region, config=SegmentConfig(shadow_chroma=0.0))
    assert m2[35:45, 20:60].all()
    small = np.zeros((60, 80), bool)
    small[0:20, 0:30] = True
    assert not (difference_segmenter(img, bg, small) & ~small).any()
    # a depth map nearer than the background's marks furniture of the background's colour too
    d, bd = np.zeros((60, 80)), np.full((60, 80), 3.0)
    d[40:50, 60:70] = 2.0
    m3 = difference_segmenter(bg, bg, region, depth=d, background_depth=bd)
    want3 = np.zeros((60, 80), bool)
    want3[40:50, 60:70] = True
    assert np.array_equal(m3, want3)
