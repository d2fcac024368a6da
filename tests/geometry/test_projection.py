import numpy as np

from gopi_geo.geometry.projection import (EMPTY_RECT, mask_coverage, overflow_ratio, project_posed, project_pixels,
                                          rect_area, rect_sum, summed_area, visible_rect, zbuffer_visibility)


def _box_face(z=4.0):
    # a 2 x 2 m face at depth z sampled every 4 cm: x = -1..1 -> u = 50 + 25 x = 25..75, step 1 pixel
    g = np.arange(-25, 26) * 0.04
    x, y = np.meshgrid(g, g)
    return np.stack([x.ravel(), y.ravel(), np.full(x.size, z)], 1)


def test_visible_rect_under_known_occluder(axis_camera):
    P = _box_face()
    depth = np.zeros((100, 100), np.float32)
    depth[:, 60:] = 2.0          # an occluder at 2 m over columns >= 60
    depth[:, :60] = 6.0          # a wall behind the box elsewhere
    mask = np.zeros((100, 100), bool)
    mask[25:76, 30:60] = True    # M: columns 30..59, rows 25..75
    vis, pix, ok, z = zbuffer_visibility(axis_camera, P, depth, mask, 0.03)
    assert ok.all() and np.allclose(z, 4.0)
    rect = visible_rect(pix[None], vis[None], 100)[0]
    assert rect.tolist() == [25, 25, 59, 75]
    sat = summed_area(mask)
    r = overflow_ratio(rect[None], sat)[0]
    assert r == 1.0 - (30 * 51) / (35 * 51)  # |R \ M| / |R| = 5 columns of 35
    assert mask_coverage(pix[None], vis[None], mask, cell=1)[0] == 1.0
    # behind the occluder everywhere: nothing visible
    vis2, pix2, _, _ = zbuffer_visibility(axis_camera, P, np.full((100, 100), 2.0, np.float32), None, 0.03)
    assert not vis2.any()
    assert visible_rect(pix2[None], vis2[None], 100)[0].tolist() == list(EMPTY_RECT)
    assert overflow_ratio(np.array([EMPTY_RECT]), sat)[0] == 1.0


def test_rect_sum_matches_brute_force():
    rng = np.random.default_rng(3)
    img = rng.random((37, 53)) < 0.3
    sat = summed_area(img)
    rects = np.array([[0, 0, 52, 36], [5, 7, 20, 9], [-4, -2, 3, 60], [10, 10, 9, 12], [40, 30, 40, 30]])
    want = [img[max(v0, 0):v1 + 1, max(u0, 0):u1 + 1].sum() if u1 >= u0 and v1 >= v0 else 0
            for u0, v0, u1, v1 in rects]
    assert rect_sum(sat, rects).tolist() == want
    assert rect_area(rects).tolist() == [53 * 37, 16 * 3, 8 * 63, 0, 1]


def test_posed_projection_matches_world_projection(axis_camera):
    rng = np.random.default_rng(1)
    P = rng.uniform(-0.5, 0.5, (50, 3))
    t = np.c_[rng.uniform(-1, 1, (7, 2)), rng.uniform(3, 5, 7)]
    yaw = rng.uniform(-np.pi, np.pi, 7)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    W = np.stack([c * P[:, 0] - s * P[:, 1] + t[:, :1], s * P[:, 0] + c * P[:, 1] + t[:, 1:2],
                  P[:, 2] + t[:, 2:]], -1)
    pix_w, z_w, ok_w = project_pixels(axis_camera, W)
    pix_p, z_p, ok_p = project_posed(axis_camera, P, t, yaw)
    np.testing.assert_allclose(z_p, z_w, atol=1e-5)
    agree = (pix_w == pix_p) & (ok_w == ok_p)
    assert agree.mean() > 0.99  # float32 rounding may flip a pixel exactly on a boundary
    # behind the camera: not in image
    pix, z, ok = project_pixels(axis_camera, np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [1.0, 0, 1.0]]))
    assert ok.tolist() == [False, True, False] and pix[1] == 50 * 100 + 50
