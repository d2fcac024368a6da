"""Named generator presets. ``hard`` is the default: what users bring (sensor noise of four depth
cameras, hand-drawn masks, off-centre principal points, reported camera poses and intrinsics a
little off) and harder rooms (clutter, textures, open doorways, chamfered and slanted walls, more
furniture off the room axes; docs/benchmark.md). ``f3d-v1`` is the first wave's benchmark (exact depth, tight masks), reproducible by name.

Sealed test split of ``hard``: ``bench make --preset hard --seed 7 --n-train 0 --n-val 0 --n-test
1527``. Seed 7 is run once per shipped model and never used for training or selection (the train
commands refuse it, ``SEALED``).
"""
from __future__ import annotations

from dataclasses import replace

from .generate import GeneratorConfig
from .sensors import SENSORS

PRESETS = {
    "f3d-v1": GeneratorConfig(),
    "hard": GeneratorConfig(sensors=SENSORS, mask_model="rough", principal_point_offset=0.03, gravity_error_deg=2.0,
                            focal_error=0.02, pp_error_px=3.0,
                            clutter=1.0, textures=True, open_door_p=0.45, reshape_p=0.5, angled=True),
}
DEFAULT_PRESET = "hard"
SEALED = {("hard", 7)}  # (preset, seed) of sealed test splits


def preset_config(name: str, **overrides) -> GeneratorConfig:
    """The GeneratorConfig of preset ``name`` with ``overrides`` (width, height, ...) applied."""
    from gopi_geo.errors import GopiInputError

    if name not in PRESETS:
        raise GopiInputError("preset", f"unknown preset {name!r}; known: {', '.join(PRESETS)}")
    return replace(PRESETS[name], **overrides)


def preset_of(config: dict) -> str | None:
    """The name of the preset whose settings (resolution aside) a manifest's ``config`` dict has, or None."""
    from .dataset import config_json

    skip = {"width", "height", "object_resolution", "with_mesh", "noise"}
    for name, cfg in PRESETS.items():
        want = {k: v for k, v in config_json(cfg).items() if k not in skip}
        if all(config.get(k, v) == v for k, v in want.items()):
            return name
    return None
