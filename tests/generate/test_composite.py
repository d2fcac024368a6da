"""The composite generator and the conditioning bundle on a generated case with its image truth."""
from __future__ import annotations

import json

import numpy as np
import pytest

from gopi_geo.bench.image_metrics import mask_iou, psnr_in
from gopi_geo.errors import GopiInputError
from gopi_geo.generate import available_generators, generate, get_generator, register_generator
from gopi_geo.generate.bundle import FILES, build_bundle
from gopi_geo.generate.composite import CompositeConfig, contact_shadow, light_gain
from gopi_geo.generate.fill import harmonic_fill
from gopi_geo.geometry.render import bounding_rect
from gopi_geo.io.images import read_mask, read_rgb
from gopi_geo.types import Placement, Pose


def test_composite_at_the_true_pose_matches_the_original_inside_m(small_case):
    case, ref, truth = small_case
    M = case.scene.mask
    g = generate(case.scene, Placement(ref.pose, 1.0, "gt"), case.furniture)
    p_comp = psnr_in(g.image, truth["rgb"], M)
    p_masked = psnr_in(case.scene.rgb, truth["rgb"], M)
    p_fill = psnr_in(g.background, truth["rgb"], M)
    assert p_comp > p_masked + 6.0  # measured 16.4 dB against 6.3 dB
    assert p_comp > p_fill + 1.0  # the furniture, not only the fill: 16.4 against 14.8 dB
    wrong = generate(case.scene, Pose(ref.pose.t + [0.3, 0.3, 0.0], ref.pose.yaw + 0.5), case.furniture)
    assert p_comp > psnr_in(wrong.image, truth["rgb"], M) + 1.5  # a wrong pose is worse: 13.7 dB
    # the composite's mask is the visible projection, which covers the true visible object
    assert np.array_equal(g.mask, g.bundle.projection.mask)
    assert mask_iou(g.mask, truth["object_mask"]) > 0.75
    # outside the generation mask the picture is the observed scene, untouched
    G = g.bundle.generation_mask
    assert np.array_equal(g.image[~G], case.scene.rgb[~G])


def test_composite_steps_each_do_their_part(small_case):
    case, ref, _ = small_case
    scene = case.scene
    plain = generate(scene, ref.pose, case.furniture, config=CompositeConfig(shadow_opacity=0.0, light_strength=0.0))
    pr = plain.bundle.projection
    assert np.array_equal(plain.image[pr.mask], pr.rgb[pr.mask])  # no lighting: the views' colours pasted
    rest = scene.mask & ~pr.mask
    assert np.array_equal(plain.image[rest], plain.background[rest])  # the rest of M: the fill
    shadow = contact_shadow(scene, case.furniture, ref.pose)
    assert shadow.max() > 0.5 and shadow[pr.mask].mean() > shadow[~pr.mask].mean()  # under and around the object
    shaded = generate(scene, ref.pose, case.furniture, config=CompositeConfig(light_strength=0.0))
    G = plain.bundle.generation_mask
    dark = ~pr.mask & (shadow > 0.2) & G
    assert dark.sum() > 100
    assert np.all(shaded.image[dark].astype(int).sum(-1) < plain.image[dark].astype(int).sum(-1))  # darker
    assert np.array_equal(shaded.image[~G], plain.image[~G])  # the shadow stays inside the generation mask
    lamp = type(case.furniture)(case.furniture.points, case.furniture.colors, "ceiling_lamp", "ceiling")
    assert contact_shadow(scene, lamp, ref.pose).max() == 0.0  # no contact shadow for ceiling furniture


def test_light_gain_follows_the_ring_around_m(small_case):
    case, _, _ = small_case
    s = case.scene
    ring_like = np.full((10, 3), 100, np.uint8)
    g0 = light_gain(s, ring_like, CompositeConfig(light_strength=0.0))
    assert np.array_equal(g0, np.ones(3))
    cfg = CompositeConfig(light_strength=1.0, light_clip=(0.0, 100.0), ring_px=3)
    from scipy import ndimage

    ring = ndimage.binary_dilation(s.mask, iterations=3) & ~s.mask & (s.depth > 0)
    want = (s.rgb[ring].mean(0) + 1.0) / 101.0
    assert np.allclose(light_gain(s, ring_like, cfg), want)


def test_harmonic_fill_interpolates_a_linear_ramp_and_keeps_known_pixels():
    u = np.arange(64, dtype=np.float64)
    img = np.repeat(np.repeat((u * 3)[None, :, None], 48, 0), 3, 2).astype(np.uint8)  # a horizontal ramp 0..189
    hole = np.zeros((48, 64), bool)
    hole[10:30, 20:40] = True
    before = img.copy()
    out = harmonic_fill(img, hole)
    assert np.array_equal(out[~hole], img[~hole]) and np.array_equal(img, before)
    assert np.abs(out[hole].astype(int) - img[hole].astype(int)).max() <= 6  # the ramp is harmonic: recovered
    with pytest.raises(GopiInputError, match="hole"):
        harmonic_fill(img, np.zeros((3, 3), bool))


def test_bundle_is_written_and_describes_the_pose(small_case, tmp_path):
    case, ref, _ = small_case
    b = build_bundle(case.scene, case.furniture, ref.pose)
    d = b.save(tmp_path / "bundle")
    assert sorted(p.name for p in d.iterdir()) == sorted(FILES.values())
    meta = json.loads((d / FILES["meta"]).read_text())
    assert np.allclose(meta["T_world_from_object"], ref.pose.matrix)
    assert meta["generation_rect"] == list(bounding_rect(case.scene.mask | b.projection.mask))
    assert meta["mask_rect"] == list(bounding_rect(case.scene.mask))
    assert len(meta["views"]) == len(case.furniture.views) == 3
    G = read_mask(d / FILES["generation_mask"])
    assert np.array_equal(G, b.generation_mask) and G[case.scene.mask].all()
    masked = read_rgb(d / FILES["masked_scene"])
    assert np.all(masked[G] == 0) and np.array_equal(masked[~G], case.scene.rgb[~G])
    assert np.array_equal(read_mask(d / FILES["projection_mask"]), b.projection.mask)
    ref_img = read_rgb(d / FILES["reference"])
    assert ref_img.shape[0] == 256 and ref_img.shape[1] > 256  # three views side by side


def test_registry_names_and_errors(small_case):
    assert {"composite", "diffusion"} <= set(available_generators())
    with pytest.raises(GopiInputError, match="generator"):
        get_generator("nope")
    with pytest.raises(GopiInputError, match="generator"):
        register_generator("composite", lambda *a, **k: None)
    case, ref, _ = small_case
    with pytest.raises(GopiInputError, match="placement"):
        generate(case.scene, "not a pose", case.furniture)
