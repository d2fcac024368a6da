"""The diffusion backend end to end on a tiny randomly initialised inpainting pipeline that this test
builds and saves itself (loaded back with the hub offline), and its configuration errors."""
from __future__ import annotations

import json

import numpy as np
import pytest

from gopi_geo.errors import GopiInputError
from gopi_geo.generate import generate
from gopi_geo.generate.diffusion import DiffusionConfig, crop_box


def _tiny_pipeline(path):
    """A diffusers StableDiffusionInpaintPipeline of a few thousand random weights, saved to ``path``:
    UNet (9 input channels: latents, mask, masked-image latents), VAE (one downsampling), a one-layer
    CLIP text encoder and a character-level CLIP tokenizer written here."""
    import torch
    from diffusers import AutoencoderKL, DDIMScheduler, StableDiffusionInpaintPipeline, UNet2DConditionModel
    from transformers import CLIPTextConfig, CLIPTextModel, CLIPTokenizer

    torch.manual_seed(0)
    unet = UNet2DConditionModel(sample_size=16, in_channels=9, out_channels=4, layers_per_block=1, block_out_channels=(8, 16),
                                norm_num_groups=4, down_block_types=("DownBlock2D", "CrossAttnDownBlock2D"),
                                up_block_types=("CrossAttnUpBlock2D", "UpBlock2D"), cross_attention_dim=16, attention_head_dim=2)
    vae = AutoencoderKL(in_channels=3, out_channels=3, latent_channels=4, block_out_channels=(8, 16), norm_num_groups=4,
                        down_block_types=("DownEncoderBlock2D",) * 2, up_block_types=("UpDecoderBlock2D",) * 2,
                        layers_per_block=1, sample_size=32)
    text = CLIPTextModel(CLIPTextConfig(hidden_size=16, intermediate_size=32, num_attention_heads=2, num_hidden_layers=1,
                                        vocab_size=64, max_position_embeddings=32, projection_dim=16, bos_token_id=0,
                                        eos_token_id=1, pad_token_id=1))
    tok_dir = path / "_tokenizer_src"
    tok_dir.mkdir(parents=True)
    vocab = {"<|startoftext|>": 0, "<|endoftext|>": 1}
    for c in "abcdefghijklmnopqrstuvwxyz,":
        vocab[c] = len(vocab)
        vocab[c + "</w>"] = len(vocab)
    (tok_dir / "vocab.json").write_text(json.dumps(vocab))
    (tok_dir / "merges.txt").write_text("#version: 0.2\n")
    tok = CLIPTokenizer(str(tok_dir / "vocab.json"), str(tok_dir / "merges.txt"), model_max_length=32)
    pipe = StableDiffusionInpaintPipeline(vae=vae, text_encoder=text, tokenizer=tok, unet=unet,
                                          scheduler=DDIMScheduler(steps_offset=1), safety_checker=None,
                                          feature_extractor=None, requires_safety_checker=False)
    out = path / "tiny_inpaint"
    pipe.save_pretrained(out)
    return out


def test_diffusion_runs_end_to_end_on_a_tiny_random_pipeline(tmp_path, monkeypatch, small_case):
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    monkeypatch.setenv("HF_HUB_DISABLE_TELEMETRY", "1")
    model = _tiny_pipeline(tmp_path)
    case, ref, truth = small_case
    scene = case.scene
    rgb_before = scene.rgb.copy()
    cfg = DiffusionConfig(model_dir=str(model), steps=2, strength=1.0, resolution=32, guidance_scale=1.0)
    g = generate(scene, ref.pose, case.furniture, "diffusion", seed=3, config=cfg)
    H, W = scene.rgb.shape[:2]
    G = g.bundle.generation_mask
    assert g.generator == "diffusion" and g.image.shape == (H, W, 3) and g.image.dtype == np.uint8
    assert np.array_equal(g.image[~G], scene.rgb[~G])  # outside the generation mask: the observed scene
    assert np.abs(g.image[G].astype(int) - g.background[G]).max() > 0  # inside: the pipeline's output
    assert g.mask.shape == (H, W) and not (g.mask & ~G).any()  # segmented inside the generation mask only
    assert np.array_equal(scene.rgb, rgb_before)
    again = generate(scene, ref.pose, case.furniture, "diffusion", seed=3, config=cfg)
    assert np.array_equal(again.image, g.image)  # seeded


def test_no_model_dir_is_an_input_error_naming_the_field(tmp_path, small_case):
    case, ref, _ = small_case
    with pytest.raises(GopiInputError, match="diffusion.model_dir.*no model directory"):
        generate(case.scene, ref.pose, case.furniture, "diffusion")
    with pytest.raises(GopiInputError, match="diffusion.model_dir.*model_index.json"):
        generate(case.scene, ref.pose, case.furniture, "diffusion", config=DiffusionConfig(model_dir=str(tmp_path)))
    (tmp_path / "model_index.json").write_text("{}")
    with pytest.raises(GopiInputError, match="diffusion.resolution"):
        generate(case.scene, ref.pose, case.furniture, "diffusion", config=DiffusionConfig(model_dir=str(tmp_path), resolution=30))


def test_crop_box_is_square_around_the_rectangle_when_the_image_allows():
    assert crop_box((100, 100, 199, 149), 640, 480, 0.25) == (75, 50, 224, 199)  # 100 px grown to 150, centred
    assert crop_box((0, 0, 39, 19), 640, 480, 0.5) == (0, 0, 79, 79)  # clipped at the corner, still square
    assert crop_box((0, 0, 599, 99), 640, 480, 0.25) == (0, 0, 639, 479)  # wider than the image is tall
