"""The image stage: pictures of the furniture in the scene at a placement.

- ``bundle``: the conditioning bundle (masked scene, projection, generation mask, reference, JSON).
- ``base``: the generators' interface ``generate(scene, placement, furniture) -> GeneratedImage`` and
  their registry (``composite`` the default, ``diffusion`` with a user-supplied model directory).
- ``composite``: projection pasted with occlusion, lighting match, contact shadow, filled hole.
- ``diffusion``: a ``diffusers`` inpainting pipeline conditioned on the bundle.
- ``fill``: hole filling from the surroundings; ``segment``: the furniture mask of a generated image.
"""
from .base import (BUILTIN, DEFAULT_GENERATOR, GeneratedImage, available_generators, generate, get_generator,
                   register_generator)
from .bundle import ConditioningBundle, build_bundle

__all__ = ["BUILTIN", "DEFAULT_GENERATOR", "GeneratedImage", "available_generators", "generate", "get_generator",
           "register_generator", "ConditioningBundle", "build_bundle"]
